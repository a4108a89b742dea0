#!/bin/sh
# The main job: install what is missing, build, compile the McQueen car paint
# (examples/mcqueen.mtl) and print its flattened PxrSurface block as JSON.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
sh .ci/deps.sh
[ -f build/build.ninja ] || meson setup build >/dev/null
ninja -C build >/dev/null
build/compiler/mtl compile examples/mcqueen.mtl -o build/mcqueen.mtlb
echo "wrote build/mcqueen.mtlb" >&2
build/compiler/mtl compile examples/mcqueen.mtl --json
