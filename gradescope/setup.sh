#!/usr/bin/env bash
# Gradescope runs this once, as root, while it builds the autograder's image (Ubuntu). It puts a
# stripped phong-oracle binary at $PHONG_ORACLE_BIN_DIR/phong-oracle (default /usr/local/bin):
#
#   1. a prebuilt binary placed beside this script (phong-oracle) is installed as it is;
#   2. otherwise the source tree shipped in the zip ($PHONG_ORACLE_CRATE, default
#      ./phong-oracle-src, the folder holding Cargo.toml) is built with `cargo build --release`,
#      installing a Rust toolchain first only if none new enough is on the PATH (the distro's
#      rustc when it is new enough, else rustup's minimal profile).
#
# The release profile keeps debug info for profiling (a 72 MB binary); here it is built without
# and stripped (about 12 MB).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BIN_DIR="${PHONG_ORACLE_BIN_DIR:-/usr/local/bin}"
CRATE="${PHONG_ORACLE_CRATE:-$HERE/phong-oracle-src}"
# The code uses let chains in `if let`: Rust 1.88 or later.
MIN_RUST_MINOR=88

mkdir -p "$BIN_DIR"
if [ -x "$HERE/phong-oracle" ]; then
    install -m 0755 "$HERE/phong-oracle" "$BIN_DIR/phong-oracle"
    echo "setup.sh: installed the prebuilt $HERE/phong-oracle as $BIN_DIR/phong-oracle"
    exit 0
fi
if [ ! -f "$CRATE/Cargo.toml" ]; then
    echo "setup.sh: neither a prebuilt $HERE/phong-oracle nor a source tree at $CRATE" >&2
    exit 1
fi

rust_ok() {
    command -v cargo >/dev/null 2>&1 || return 1
    local minor
    minor="$(rustc --version 2>/dev/null | sed -n 's/^rustc 1\.\([0-9]*\).*/\1/p')"
    [ -n "$minor" ] && [ "$minor" -ge "$MIN_RUST_MINOR" ]
}

if ! rust_ok && [ -x "$HOME/.cargo/bin/cargo" ]; then
    export PATH="$HOME/.cargo/bin:$PATH"
fi
if ! rust_ok && command -v apt-get >/dev/null 2>&1; then
    # The distro's toolchain, when it is new enough (Ubuntu 24.04's rustc is not; later ones may be).
    apt-get install -y --no-install-recommends cargo rustc ca-certificates curl build-essential \
        >/dev/null 2>&1 || true
fi
if ! rust_ok; then
    command -v curl >/dev/null 2>&1 || apt-get install -y --no-install-recommends curl ca-certificates
    curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
    export PATH="$HOME/.cargo/bin:$PATH"
fi
rust_ok || { echo "setup.sh: no Rust toolchain 1.$MIN_RUST_MINOR or later" >&2; exit 1; }

# nv-flip compiles FLIP's C++ code: a C++ compiler too.
if ! command -v c++ >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
    apt-get install -y --no-install-recommends build-essential
fi

cd "$CRATE"
CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_STRIP=symbols \
    cargo build --release --locked --bin phong-oracle
target="${CARGO_TARGET_DIR:-$CRATE/target}/release/phong-oracle"
install -m 0755 "$target" "$BIN_DIR/phong-oracle"
command -v strip >/dev/null 2>&1 && strip "$BIN_DIR/phong-oracle" || true
ls -l "$BIN_DIR/phong-oracle"
