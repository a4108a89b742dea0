#!/bin/sh
# Install into a scratch prefix, then build and run examples/batch_compile.c
# against the installed headers, libraries, pkg-config file and stdlib.
#   install_test.sh BUILD_DIR SOURCE_DIR [EXTRA_CFLAGS]
set -eu
BUILD=$1
SRC=$2
EXTRA=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
meson install -C "$BUILD" --destdir "$tmp/root" --no-rebuild >"$tmp/install.log" 2>&1 ||
    { cat "$tmp/install.log"; exit 1; }
pc=$(find "$tmp/root" -name mtl.pc | head -n 1)
[ -n "$pc" ] || { echo "FAIL: no mtl.pc installed"; exit 1; }
prefix_root=$tmp/root$(sed -n 's/^prefix=//p' "$pc")
for f in bin/mtl include/mtl/compiler.h include/mtl/block.h include/mtl/schema.h; do
    found=$(find "$tmp/root" -path "*/$f" | head -n 1)
    [ -n "$found" ] || { echo "FAIL: $f not installed"; exit 1; }
done
stdlib=$(find "$tmp/root" -path '*/share/mtl/stdlib/CarPaint.mtl' | head -n 1)
[ -n "$stdlib" ] || { echo "FAIL: stdlib not installed"; exit 1; }
pcx="pkg-config --define-variable=prefix=$prefix_root"
cflags=$(PKG_CONFIG_PATH=$(dirname "$pc") $pcx --cflags mtl)
libs=$(PKG_CONFIG_PATH=$(dirname "$pc") $pcx --libs mtl)
# shellcheck disable=SC2086
cc -std=c11 $EXTRA -o "$tmp/batch" "$SRC/examples/batch_compile.c" $cflags $libs ||
    { echo "FAIL: examples/batch_compile.c does not build against the installed package"; exit 1; }
mkdir "$tmp/out"
OCIO=$(find "$tmp/root" -name config.ocio | head -n 1) MTL_STDLIB_DIR=$(dirname "$stdlib") "$tmp/batch" "$tmp/out" "$SRC/examples/mcqueen_constant.mtl" \
    "$SRC/stdlib_materials/Plastic.mtl" >"$tmp/run.log" 2>&1 ||
    { cat "$tmp/run.log"; exit 1; }
[ -s "$tmp/out/McQueen.mtlb" ] && [ -s "$tmp/out/Plastic.mtlb" ] ||
    { echo "FAIL: blocks not written"; cat "$tmp/run.log"; exit 1; }
"$BUILD/compiler/mtl" info "$tmp/out/McQueen.mtlb" >/dev/null ||
    { echo "FAIL: the installed build's block does not read back"; exit 1; }
echo "install: ok ($prefix_root)"
