#!/usr/bin/env bash
# Regenerates every external (cross-renderer) fixture from scratch: fixtures/mitsuba/ and
# fixtures/pyrender/, images and provenance manifests. References change only when this is run.
#   scripts/regen_fixtures.sh [--spp N]      (Mitsuba samples per pixel, default 256)
# Takes about 10 minutes on 2 cores (Mitsuba's scalar_rgb variant with a Python BSDF is slow).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SPP=256
if [ "${1:-}" = "--spp" ]; then SPP="$2"; fi
bash scripts/setup_python.sh
PY=.venv/bin/python
export PYOPENGL_PLATFORM=egl

# Scenes Mitsuba can express (phong shading, no ambient, 1/d^2 point lights, black background)
MITSUBA_SCENES="xr_diffuse_sphere xr_phong_sphere xr_blinn_quad xr_three_lights xr_colored_spheres xr_directional"
# pyrender renders all of those plus the flat / Gouraud / ambient ones
PYRENDER_SCENES="$MITSUBA_SCENES xr_flat_provoking xr_flat_centroid xr_gouraud_ambient"
# and these again with every object's shading overridden (--mode)
PYRENDER_MODES="xr_three_lights:gouraud xr_three_lights:flat"

rm -rf fixtures/mitsuba fixtures/pyrender
mkdir -p fixtures/mitsuba fixtures/pyrender

for s in $PYRENDER_SCENES; do
    $PY scripts/render_pyrender.py "fixtures/scenes/$s.toml" -o "fixtures/pyrender/$s.exr" \
        --manifest "fixtures/pyrender/$s.json"
done
for sm in $PYRENDER_MODES; do
    s="${sm%%:*}"; m="${sm##*:}"
    $PY scripts/render_pyrender.py "fixtures/scenes/$s.toml" --mode "$m" \
        -o "fixtures/pyrender/$s.$m.exr" --manifest "fixtures/pyrender/$s.$m.json"
done
for s in $MITSUBA_SCENES; do
    $PY scripts/render_mitsuba.py "fixtures/scenes/$s.toml" --spp "$SPP" \
        -o "fixtures/mitsuba/$s.exr" --manifest "fixtures/mitsuba/$s.json"
    # pixels where Mitsuba's shadow rays darken a surface SPEC lights (shadow terminator)
    $PY scripts/raycast_check.py "fixtures/scenes/$s.toml" \
        --shadow-mask "fixtures/mitsuba/$s.shadowmask.png" > /dev/null
done
echo "regen_fixtures: done; check with .venv/bin/python scripts/check_fixtures.py" >&2
