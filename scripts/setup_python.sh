#!/usr/bin/env bash
# Idempotent setup for the cross-renderer scripts: Debian packages for headless EGL (Mesa
# llvmpipe) and a virtualenv at the repository root (.venv, git-ignored) with the exact
# packages of scripts/requirements.txt. Safe to run again: it only does what is missing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REQ="$ROOT/scripts/requirements.txt"
VENV="$ROOT/.venv"

# 1. Debian packages pyrender needs for PYOPENGL_PLATFORM=egl (osmesa does not work here).
missing=()
for pkg in libegl1 libgl1-mesa-dri; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ "${#missing[@]}" -gt 0 ]; then
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    echo "setup_python: installing ${missing[*]}" >&2
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# 2. The virtualenv (python3 >= 3.11 for tomllib).
PY="${PYTHON:-python3}"
"$PY" -c 'import sys; assert sys.version_info >= (3, 11), "need Python >= 3.11 (tomllib)"'
if [ ! -x "$VENV/bin/python" ]; then
    echo "setup_python: creating $VENV" >&2
    "$PY" -m venv "$VENV"
fi

# 3. Requirements, only when they changed since the last successful install.
STAMP="$VENV/.xr-requirements.sha256"
want="$(sha256sum "$REQ" | cut -d' ' -f1)"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$want" ]; then
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$REQ"
    echo "$want" > "$STAMP"
fi

# 4. A quick check that both renderers import.
PYOPENGL_PLATFORM=egl "$VENV/bin/python" -c '
import mitsuba, pyrender, OpenEXR, trimesh, numpy
mitsuba.set_variant("scalar_rgb")
print("setup_python: ok (mitsuba", mitsuba.__version__ + ", pyrender", pyrender.__version__ + ", numpy", numpy.__version__ + ")")
' >&2
