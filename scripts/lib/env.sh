# Shared set-up of the scripts: a Rust toolchain and a shared target dir.
# Sourced, not run.

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/pdp-feedback/target}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"

step() { printf '\n== %s\n' "$*" >&2; }

if ! command -v cargo >/dev/null 2>&1; then
    if [ -x "$HOME/.cargo/bin/cargo" ]; then
        export PATH="$HOME/.cargo/bin:$PATH"
    else
        echo "scripts: cargo not found: install the Rust toolchain (https://rustup.rs)" >&2
        exit 2
    fi
fi

# The release binaries the scripts run.
BIN="$CARGO_TARGET_DIR/release"
build_release() {
    step "cargo build --release $*"
    cargo build --release --locked "$@"
}

# Every binary the scripts and the tests run (the stack's, pdp-design,
# pdp-timing, noise-study, raw-chain, pdp-domain), in one build with one
# feature set: tests/src/stack.rs builds exactly this, so a script after the
# tests (or the tests after a script) compiles nothing.
BUILD_BINS=(--workspace --bins)
build_stack() {
    build_release "${BUILD_BINS[@]}"
}
