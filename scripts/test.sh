#!/usr/bin/env bash
# Sets up and runs every test of the workspace.
#
# The build goes to a target directory outside the clone (CARGO_TARGET_DIR,
# default ~/.cache/pdp-feedback/target), so that fresh clones on one machine
# share warm builds.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh

# Release, like the scripts: one build of the large dependencies (rerun)
# serves the tests, the demo and the benchmarks.
step "cargo test --release (workspace)"
cargo test --workspace --release --locked --no-fail-fast "$@"
