#!/usr/bin/env bash
# Publishes a measured report into docs/: DOC.md is DIR/report.md under a
# stamp (date, commit, machine), its figures copied beside it into
# DOC/ (the .md's name without the extension) and linked from there.
#
#   scripts/lib/publish-report.sh DIR DOC.md "HOW IT WAS RUN"
set -euo pipefail
[ $# -eq 3 ] || { echo "publish-report: usage: DIR DOC.md COMMAND" >&2; exit 2; }
dir=$1 doc=$2 how=$3
[ -f "$dir/report.md" ] || { echo "publish-report: $dir/report.md: no report to publish" >&2; exit 2; }
figures=${doc%.md}
mkdir -p "$(dirname "$doc")" "$figures"
for f in "$dir"/*.svg "$dir"/*.png; do [ -f "$f" ] && cp "$f" "$figures/"; done
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$([ -z "$(git status --porcelain -- . ':!docs' ':!out' 2>/dev/null)" ] || echo ", with uncommitted changes")
machine="$(nproc) CPUs, $(awk '/MemTotal/ { printf "%.0f GB", $2 / 1048576 }' /proc/meminfo), $(uname -sr)"
{
    echo "<!-- Written by ${how%% *} --publish; do not edit by hand. -->"
    echo "*Measured $(date -u +%Y-%m-%d) at commit $commit$dirty on this machine ($machine): \`$how\`.*"
    echo
    sed -E "s#\]\(([^/)]+\.(svg|png))\)#](${figures##*/}/\1)#g" "$dir/report.md"
} > "$doc"
echo "publish-report: $doc (figures in $figures/)" >&2
