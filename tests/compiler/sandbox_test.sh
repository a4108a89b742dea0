#!/bin/sh
# tests/compiler/sandbox_test.sh - `--sandbox DIR` (docs/robustness.md):
# imports and texture() files may only resolve inside the sandbox folders (and
# the stdlib folder). Each way out is refused at the path's span: '..', an
# absolute path, a symbolic link, a -I folder outside; for check, compile and
# preview, and for a .mtlb block whose texture table points outside.
# usage: sandbox_test.sh MTL_EXECUTABLE SOURCE_ROOT
cli_name=sandbox
. "$(dirname "$0")/cli_lib.sh"

mkdir -p "$work/root/sub" "$work/outside" "$work/inc"
cat >"$work/outside/secret.mtl" <<'MTL'
material Secret { diffuse { diffuseGain = 1; } }
MTL
sed 's/Secret/Inside/' "$work/outside/secret.mtl" >"$work/root/sub/inside.mtl"
cp "$work/outside/secret.mtl" "$work/inc/secret.mtl"
ln -s ../outside/secret.mtl "$work/root/link.mtl"
ln -s ../outside "$work/root/linkdir"
printf 'import "../outside/secret.mtl";\nsurface S = Secret;\n' >"$work/root/dotdot.mtl"
printf 'import "sub/../../outside/secret.mtl";\nsurface S = Secret;\n' >"$work/root/dotdot2.mtl"
printf 'import "%s/outside/secret.mtl";\nsurface S = Secret;\n' "$work" >"$work/root/abs.mtl"
printf 'import "link.mtl";\nsurface S = Secret;\n' >"$work/root/symlink.mtl"
printf 'import "linkdir/secret.mtl";\nsurface S = Secret;\n' >"$work/root/symdir.mtl"
printf 'import "secret.mtl";\nsurface S = Secret;\n' >"$work/root/search.mtl"
printf 'import "sub/inside.mtl";\nimport "../root/sub/inside.mtl";\nimport "Plastic.mtl";\nsurface S = Inside over Plastic;\n' >"$work/root/good.mtl"

# Each escape, refused at the import's span; without --sandbox the same files compile.
for cmd in check compile preview; do
    extra=""
    [ "$cmd" = preview ] && extra="--size 8x8 --spp 1 -o $work/p.png"
    run 1 "$cmd: '..'" $cmd root/dotdot.mtl --sandbox root $extra &&
        has "$logs/err" "root/dotdot.mtl:1:8: error: import '../outside/secret.mtl' is outside the sandbox: '..' leads to '$work/outside/secret.mtl'" "$cmd '..'"
    absent "$work/p.png" "$cmd: nothing written"
done
run 1 "'..' inside a path" check root/dotdot2.mtl --sandbox root &&
    has "$logs/err" "error: import 'sub/../../outside/secret.mtl' is outside the sandbox: '..'" "dotdot2"
run 1 "absolute path" compile root/abs.mtl --sandbox root -o "$work/abs.mtlb" &&
    has "$logs/err" "root/abs.mtl:1:8: error: import '$work/outside/secret.mtl' is outside the sandbox: an absolute path leads to" "absolute"
absent "$work/abs.mtlb" "absolute: no block written"
run 1 "symbolic link to a file" check root/symlink.mtl --sandbox root &&
    has "$logs/err" "root/symlink.mtl:1:8: error: import 'link.mtl' is outside the sandbox: a symbolic link leads to '$work/outside/secret.mtl'" "symlink"
has "$logs/err" "       ^~~~~~~~~~" "symlink: the caret under the path"
run 1 "symbolic link to a folder" check root/symdir.mtl --sandbox root &&
    has "$logs/err" "error: import 'linkdir/secret.mtl' is outside the sandbox: a symbolic link leads to" "symdir"
run 1 "a -I folder outside" check root/search.mtl -I inc --sandbox root &&
    has "$logs/err" "error: import 'secret.mtl' is outside the sandbox: the search folder 'inc' leads to" "search folder"
run 0 "a -I folder given as a second root" check root/search.mtl -I inc --sandbox root --sandbox inc
run 0 "imports inside, '..' that stays inside, the stdlib" check root/good.mtl --sandbox root
run 0 "no sandbox: '..' allowed" check root/dotdot.mtl
run 0 "no sandbox: a symbolic link allowed" check root/symlink.mtl
run 2 "a sandbox that is not a folder" check root/good.mtl --sandbox nowhere &&
    has "$logs/err" "--sandbox 'nowhere' is not a folder" "not a folder"

# Nothing outside the sandbox is looked at: a path that leads out is refused
# in the same words whether or not the file it names exists, so a library
# cannot learn what is outside (the message differs only in the path).
ln -s ../outside/nothing.mtl "$work/root/deadlink.mtl"
ln -s loop2.mtl "$work/root/loop1.mtl"
ln -s loop1.mtl "$work/root/loop2.mtl"
ln -s sub/inside.mtl "$work/root/innerlink.mtl"
printf 'import "../outside/nothing.mtl";\nsurface S = Secret;\n' >"$work/root/dotdot_missing.mtl"
printf 'import "%s/outside/nothing.mtl";\nsurface S = Secret;\n' "$work" >"$work/root/abs_missing.mtl"
printf 'import "deadlink.mtl";\nsurface S = Secret;\n' >"$work/root/deadlink_user.mtl"
printf 'import "nothing.mtl";\nsurface S = Secret;\n' >"$work/root/search_missing.mtl"
printf 'import "loop1.mtl";\nsurface S = Secret;\n' >"$work/root/loop.mtl"
printf 'import "innerlink.mtl";\nsurface S = Inside;\n' >"$work/root/innerlink_user.mtl"
printf 'import "linkdir/../root/sub/inside.mtl";\nsurface S = Inside;\n' >"$work/root/linkup.mtl"
run 1 "'..' to a file that does not exist" check root/dotdot_missing.mtl --sandbox root &&
    has "$logs/err" "error: import '../outside/nothing.mtl' is outside the sandbox: '..' leads to '$work/outside/nothing.mtl'" "'..' missing: same words"
run 1 "an absolute path to a file that does not exist" check root/abs_missing.mtl --sandbox root &&
    has "$logs/err" "error: import '$work/outside/nothing.mtl' is outside the sandbox: an absolute path leads to '$work/outside/nothing.mtl'" "absolute missing: same words"
run 1 "a symbolic link to a file that does not exist" check root/deadlink_user.mtl --sandbox root &&
    has "$logs/err" "error: import 'deadlink.mtl' is outside the sandbox: a symbolic link leads to '$work/outside/nothing.mtl'" "dead link: same words"
run 1 "a -I folder outside, file not there" check root/search_missing.mtl -I inc --sandbox root &&
    has "$logs/err" "error: import 'nothing.mtl' is outside the sandbox: the search folder 'inc' leads to '$work/inc/nothing.mtl'" "search folder missing: same words"
run 1 "not found inside the sandbox" check root/search_missing.mtl --sandbox root &&
    has "$logs/err" "error: import 'nothing.mtl' not found" "missing inside: not found"
run 1 "a loop of symbolic links" check root/loop.mtl --sandbox root &&
    has "$logs/err" "error: import 'loop1.mtl' is refused by the sandbox: more than 40 symbolic links, the last at '$work/root/loop" "link loop"
run 1 "'..' after a link goes from the link's target" check root/linkup.mtl --sandbox root &&
    has "$logs/err" "error: import 'linkdir/../root/sub/inside.mtl' is outside the sandbox: a symbolic link leads to '$work/outside/../root/sub/inside.mtl'" "link then '..'"
run 0 "a symbolic link that stays inside" check root/innerlink_user.mtl --sandbox root

# Textures: the same rules for texture("...").
if run 0 "make a texture" texgen dirt -o "$work/outside/mask.png" --size 16; then
    cp "$work/outside/mask.png" "$work/root/mask.png"
    ln -s ../outside/mask.png "$work/root/masklink.png"
    for t in ../outside/mask.png masklink.png "$work/outside/mask.png"; do
        printf 'material T { diffuse { diffuseGain = texture("%s", channel: "r"); } }\n' "$t" \
            >"$work/root/tex.mtl"
        run 1 "texture '$t'" compile root/tex.mtl --sandbox root &&
            has "$logs/err" "root/tex.mtl:1:46: error: texture '$t' is outside the sandbox" "texture $t"
        run 0 "texture '$t' without a sandbox" compile root/tex.mtl -o "$work/tex.mtlb"
    done
    printf 'material T { diffuse { diffuseGain = texture("../outside/none.png", channel: "r"); } }\n' \
        >"$work/root/tex_missing.mtl"
    run 1 "texture '..' to a file that does not exist" compile root/tex_missing.mtl --sandbox root &&
        has "$logs/err" "error: texture '../outside/none.png' is outside the sandbox: '..' leads to '$work/outside/none.png'" "texture missing: same words"
    # A block file made without a sandbox names the outside texture: preview
    # with --sandbox refuses it before rendering.
    run 1 "block with an outside texture" preview "$work/tex.mtlb" --sandbox root \
        --size 8x8 --spp 1 -o "$work/p.png" &&
        has "$logs/err" "tex.mtlb: texture 0 '$work/outside/mask.png' is outside the sandbox" "block texture"
    absent "$work/p.png" "block texture: nothing written"
    printf 'material T { diffuse { diffuseGain = texture("mask.png", channel: "r"); } }\n' \
        >"$work/root/tex.mtl"
    run 0 "texture inside" compile root/tex.mtl --sandbox root -o "$work/in.mtlb"
    run 0 "block with an inside texture" preview "$work/in.mtlb" --sandbox root \
        --size 8x8 --spp 1 -o "$work/p.png"
fi

echo "$cases cases, $failures failed"
[ "$failures" -eq 0 ]
