#!/bin/sh
# The hair albedo test grid of the course notes' Figure 14 (docs/hair_preview.md):
# four fibre colours (columns) by six rows: (a) the input albedo, (b) no
# inversion, white furnace, direct light only and no shadowing, (c) no
# inversion, white furnace, global illumination and shadowing, (d) with
# inversion (hairColorSource volume) in the white furnace, (e) under interior
# light (the built-in studio) and (f) exterior light (the built-in sky).
# Installs what is missing, builds, renders every cell as a hair scene of
# `mtl preview` (examples/hair_grid.c) and writes docs/hair_grid.png; prints
# the perceived colour of each ball's centre against its input.
#   sh examples/hair_grid.sh [CELL_PIXELS [SPP]]   (default 128 and 32)
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
sh .ci/deps.sh
[ -f build/build.ninja ] || meson setup build >/dev/null
ninja -C build >/dev/null
build/examples/hair_grid docs/hair_grid.png "${1:-128}" "${2:-32}"
