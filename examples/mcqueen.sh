#!/bin/sh
# The main job: install what is missing, build, make the car paint's
# procedural textures (mtl texgen, into build/textures when missing), compile
# the McQueen car paint (examples/mcqueen.mtl), print its flattened
# PxrSurface block and pattern program as JSON, and path-trace its material
# ball: examples/mcqueen.png (sRGB, 256x256, 64 spp) and the scene-linear
# build/mcqueen.exr.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
sh .ci/deps.sh
[ -f build/build.ninja ] || meson setup build >/dev/null
ninja -C build >/dev/null
sh examples/mcqueen_textures.sh build/compiler/mtl build/textures
build/compiler/mtl compile examples/mcqueen.mtl -o build/mcqueen.mtlb
echo "wrote build/mcqueen.mtlb" >&2
build/compiler/mtl compile examples/mcqueen.mtl --json
build/compiler/mtl preview examples/mcqueen.mtl -o examples/mcqueen.png --exr build/mcqueen.exr
echo "wrote examples/mcqueen.png and build/mcqueen.exr" >&2
