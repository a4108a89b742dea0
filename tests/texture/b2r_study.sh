#!/bin/sh
# Bump-To-Roughness study: make the flakes normal map (mtl texgen), its slope
# moments (mtl b2r), and compare B2R and plain filtered normal mapping with
# the supersampled reference at every footprint (test_b2r).
#   sh tests/texture/b2r_study.sh MTL TEST_B2R WORK_DIR [CSV SVG]
# The chart in docs/study (from the source tree, after ninja -C build):
#   sh tests/texture/b2r_study.sh build/compiler/mtl build/tests/texture/test_b2r \
#      build/b2r-study docs/study/b2r.csv docs/study/b2r.svg
set -eu
mtl=$1 study=$2 work=$3
shift 3
mkdir -p "$work"
"$mtl" texgen flakes --size 256 --seed 1 -o "$work/flakes.exr"
"$mtl" b2r "$work/flakes.exr" -o "$work/flakes_b2r.tx"
exec "$study" "$work/flakes.exr" "$work/flakes_b2r.tx" "$@"
