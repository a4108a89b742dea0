#!/bin/sh
# Bump-To-Roughness through the whole path (test_b2r_bsdf): make a flakes
# normal map (mtl texgen) and its slope moments (mtl b2r), then compare the
# compiled block's BSDF with the pure b2r_combine + specular lobe.
#   sh tests/texture/b2r_bsdf.sh MTL TEST_B2R_BSDF WORK_DIR
set -eu
mtl=$1 test=$2 work=$3
mkdir -p "$work"
"$mtl" texgen flakes --size 128 --seed 3 -o "$work/flakes.exr"
"$mtl" b2r "$work/flakes.exr" -o "$work/flakes_b2r.tx"
exec "$test" "$work" "$work/flakes_b2r.tx"
