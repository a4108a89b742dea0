#!/bin/sh
# The subsurface comparison grid of docs/subsurface.md and the README: the
# stdlib Marble's medium on a 25 mm ball (examples/subsurface/marble_models.mtl)
# as its Lambert equivalent and with each of the four models (Jensen's
# dipole, d'Eon's better dipole, Burley's normalized diffusion, the random
# walk), side by side and labelled, in the studio light; and the same grid's
# subsurface AOV. 5 x 160 x 160 pixels, 256 samples per pixel: about 20 s of CPU on
# the 2-core machine.
#   sh examples/subsurface_grid.sh [BUILD_DIR] [OUT_DIR]   (default: build, docs)
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
BUILD=${1:-build}
OUT=${2:-docs}
[ -f "$BUILD/build.ninja" ] || meson setup "$BUILD" >/dev/null
ninja -C "$BUILD" compiler/mtl >/dev/null
mkdir -p "$OUT"
"$BUILD/compiler/mtl" preview examples/subsurface/marble_models.mtl --scene grid \
    --size 800x160 --spp 256 --seed 1 --aov subsurface -o "$OUT/subsurface_grid.png"
echo "wrote $OUT/subsurface_grid.png and $OUT/subsurface_grid.subsurface.png" >&2
