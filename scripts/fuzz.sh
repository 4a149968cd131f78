#!/usr/bin/env bash
# Fuzzes the plant-file and controller-file parsers and validators
# (fuzz/fuzz_targets/*.rs) with cargo-fuzz (libFuzzer, AddressSanitizer) for
# SECONDS each, starting from the repository's own files, and prints each
# target's executions and the corpus it grew. A crash ends that target with
# the input saved under DIR/artifacts/TARGET/, and the script then exits 1
# (after the other targets). Needs a nightly
# toolchain (rustup); installs cargo-fuzz from crates.io if missing.
#
#   scripts/fuzz.sh [--seconds 60] [--targets plant_file,controller_file] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "fuzz: $*" >&2; exit 2; }

seconds=60 targets=plant_file,controller_file out=out/fuzz
while [ $# -gt 0 ]; do
    case "$1" in -h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --seconds) seconds=$2; shift 2;;
        --targets) targets=$2; shift 2;;
        --out) out=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
case "$seconds" in ""|*[!0-9]*|0) die "--seconds $seconds: a whole number >= 1";; esac
for t in ${targets//,/ }; do
    [ -f "fuzz/fuzz_targets/$t.rs" ] || die "--targets: no fuzz target $t (see fuzz/fuzz_targets)"
done
cargo +nightly --version >/dev/null 2>&1 || die "no nightly toolchain: rustup toolchain install nightly"
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz: installing cargo-fuzz" >&2
    cargo install cargo-fuzz --locked
fi
export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-$HOME/.cache/pdp-feedback/fuzz-target}"

declare -A seeds=([plant_file]=plants [controller_file]=controllers)
status=0
for t in ${targets//,/ }; do
    corpus="$out/corpus/$t" artifacts="$out/artifacts/$t/"
    mkdir -p "$corpus" "$artifacts"
    echo "fuzz: $t for $seconds s" >&2
    set +e
    cargo +nightly fuzz run "$t" "$corpus" "${seeds[$t]}" -- -max_total_time="$seconds" \
        -artifact_prefix="$artifacts" -print_final_stats=1 > "$out/$t.log" 2>&1
    rc=$?
    set -e
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/$t.log" | tail -1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$out/$t.log" | tail -1)
    if [ "$rc" -eq 0 ]; then
        echo "fuzz: $t: no crash in $seconds s: ${execs:-?} executions (${rate:-?}/s), corpus $(find "$corpus" -type f | wc -l) inputs" >&2
    elif grep -q '^error' "$out/$t.log"; then
        echo "fuzz: $t: the build failed; see $out/$t.log" >&2
        status=1
    else
        echo "fuzz: $t: FAILED (status $rc) after ${execs:-?} executions; input in $artifacts; log $out/$t.log:" >&2
        grep -E 'panicked|ERROR|SUMMARY' "$out/$t.log" | head -5 >&2 || true
        status=1
    fi
done
exit "$status"
