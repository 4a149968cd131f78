#!/usr/bin/env bash
# Sets up and runs every test of the workspace.
#
# The build goes to a target directory outside the clone (CARGO_TARGET_DIR,
# default ~/.cache/pdp-feedback/target), so that fresh clones on one machine
# share warm builds.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh

step "cargo test (workspace)"
cargo test --workspace --locked --no-fail-fast "$@"
