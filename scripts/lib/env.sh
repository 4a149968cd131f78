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

# The stack's binaries (plant-proc, noise-proc, controller-proc, recorder, pdp-domain).
build_stack() {
    build_release -p plant-proc -p noise-proc -p controller-proc -p recorder -p wire --features wire/bus
}
