#!/bin/sh
# Regenerate the render-regression references tests/preview/ref/*.exr
# (64 x 64, 2048 samples per pixel each; a few seconds per material on two
# cores). Run after a change that is meant to change the pictures, look at
# the new images, and commit them with the change.
#   sh tests/preview/make_refs.sh [BUILD_DIR]     (default: build)
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-build}
cd "$ROOT"
ninja -C "$BUILD" tests/preview/test_preview_regress >/dev/null
mkdir -p tests/preview/ref
"$BUILD/tests/preview/test_preview_regress" --write-refs tests/preview/ref
