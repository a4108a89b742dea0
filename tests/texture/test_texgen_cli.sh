#!/bin/sh
# mtl texgen and mtl b2r on the command line: every kind is written, the same
# seed gives the same texels, another seed others, bad usage and bad input
# fail with the documented exit statuses and leave no file.
#   sh tests/texture/test_texgen_cli.sh MTL WORK_DIR
set -u
mtl=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
failed=0
fail() { echo "FAIL: $*" >&2; failed=1; }
expect() { # expect STATUS command...
    want=$1; shift
    "$@" >"$work/out.txt" 2>"$work/err.txt"
    got=$?
    [ "$got" -eq "$want" ] || fail "exit $got (wanted $want): $* : $(cat "$work/err.txt")"
}
for kind in sticker dirt flakes scratches; do
    expect 0 "$mtl" texgen $kind -o "$work/$kind.exr" --size 64 --seed 3
    expect 0 "$mtl" texgen $kind -o "$work/$kind.again.exr" --size 64x64 --seed 3
    expect 0 "$mtl" texgen $kind -o "$work/$kind.png" --size 64
    expect 0 "$mtl" texgen $kind -o "$work/$kind.other.exr" --size 64 --seed 4
    # Same seed, same texels: the two EXR files read back the same (b2r of
    # each gives the same report line).
    "$mtl" b2r "$work/$kind.exr" -o "$work/a.tx" | sed 's/.*(/(/' >"$work/a.txt"
    "$mtl" b2r "$work/$kind.again.exr" -o "$work/b.tx" | sed 's/.*(/(/' >"$work/b.txt"
    "$mtl" b2r "$work/$kind.other.exr" -o "$work/c.tx" | sed 's/.*(/(/' >"$work/c.txt"
    cmp -s "$work/a.txt" "$work/b.txt" || fail "$kind: seed 3 twice differs"
    [ "$kind" = sticker ] || ! cmp -s "$work/a.txt" "$work/c.txt" || fail "$kind: seeds 3 and 4 agree"
    [ -s "$work/$kind.png" ] || fail "$kind.png not written"
done
# A mask read as a height map gives slopes; a .tx output is a MIP texture.
expect 0 "$mtl" texgen dirt -o "$work/dirt.tx" --size 64
expect 0 "$mtl" b2r "$work/dirt.exr" -o "$work/dirt_b2r.tx"
grep -q "height map" "$work/out.txt" || fail "dirt.exr not read as a height map"
expect 2 "$mtl" texgen bogus -o "$work/bogus.png"
expect 2 "$mtl" texgen sticker
expect 2 "$mtl" texgen sticker -o "$work/x.png" --size 4
expect 2 "$mtl" texgen sticker -o "$work/x.png" --size 64x32
expect 2 "$mtl" b2r "$work/flakes.exr"
expect 1 "$mtl" b2r "$work/no-such.exr" -o "$work/none.tx"
grep -q "no-such.exr" "$work/err.txt" || fail "the missing file is not named"
expect 1 "$mtl" texgen sticker -o "$work/no-such-dir/x.png" --size 16
for f in bogus.png x.png none.tx no-such-dir/x.png; do
    [ ! -e "$work/$f" ] || fail "$f was written"
done
ls -a "$work" | grep -q '\.tmp' && fail "a temporary file was left"
[ $failed -eq 0 ] && echo "texgen and b2r command lines: ok"
exit $failed
