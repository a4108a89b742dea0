#!/bin/sh
# tests/preview/test_preview_cli.sh - `mtl preview` on the command line: the
# outputs it writes, identical EXRs for 1 and 2 threads, AOV layers and files
# (lobes and layer masks), the contact sheet, and bad input (missing environment file, unknown view,
# unwritable output, zero size or spp, unknown lobe, an interrupted render):
# each a clear error with the right exit status and nothing written.
#
# Usage: test_preview_cli.sh MTL_EXECUTABLE SOURCE_ROOT
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 MTL_EXECUTABLE SOURCE_ROOT" >&2
    exit 2
fi
case $1 in /*) MTL=$1 ;; *) MTL=$(pwd)/$1 ;; esac
case $2 in /*) ROOT=$2 ;; *) ROOT=$(pwd)/$2 ;; esac
unset MTL_STDLIB_DIR OCIO

work=$(mktemp -d "${TMPDIR:-/tmp}/mtl-preview-cli.XXXXXX") || exit 1
trap 'rm -rf "$work"' EXIT
trap 'exit 1' HUP TERM
cases=0
failures=0

fail() {
    failures=$((failures + 1))
    printf 'FAIL: %s\n' "$*"
    sed -n '1,10s/^/    stderr: /p' "$work/err"
}

# run STATUS DESCRIPTION ARG...: `mtl preview ARG...` in $work.
run() {
    expected=$1 desc=$2
    shift 2
    cases=$((cases + 1))
    (cd "$work" && exec "$MTL" preview "$@") >"$work/out" 2>"$work/err"
    status=$?
    [ "$status" -eq "$expected" ] || fail "$desc: exit status $status, expected $expected"
}

# says TEXT DESCRIPTION: the last stderr contains TEXT.
says() {
    cases=$((cases + 1))
    grep -qF -- "$1" "$work/err" || fail "$2: stderr lacks '$1'"
}

exists() {
    cases=$((cases + 1))
    [ -s "$work/$1" ] || fail "$2: $1 was not written"
}

# absent DESCRIPTION: nothing but the fixtures is in $work.
absent() {
    cases=$((cases + 1))
    left=$(cd "$work" && ls -A | grep -v -e '^white.mtl$' -e '^two.mtl$' -e '^two.mtlb$' \
        -e '^out$' -e '^err$' -e '^sheet$')
    [ -z "$left" ] || fail "$1: left files behind: $left"
}

clean() { (cd "$work" && rm -f ./*.png ./*.exr ./.*.tmp* 2>/dev/null); }

mcq=$ROOT/examples/mcqueen_constant.mtl
small="--size 24x20 --spp 2"
cat >"$work/white.mtl" <<'MTL'
material White { diffuse { diffuseGain = 1; diffuseColor = rgb(1); } }
MTL
cat >"$work/two.mtl" <<'MTL'
material A { diffuse { diffuseColor = rgb(0.5); } }
material B { specular { specularFaceColor = rgb(1); } }
surface S = B mask 0.25 over A over B mask 0.5;
MTL

# Success: PNG and EXR, the closing line, no progress bar when not a terminal.
run 0 "preview" "$mcq" $small -o a.png --exr a.exr
exists a.png "preview"
exists a.exr "preview"
says "camera samples/s" "closing line"
cases=$((cases + 1))
grep -q "rendering \[" "$work/err" && fail "a progress bar was drawn on a non-terminal"

# 1 and 2 threads: the same image (the PNGs: an EXR header carries the time
# it was written; test_preview_threads compares the floats bit for bit).
run 0 "1 thread" "$mcq" $small --threads 1 -o t1.png
run 0 "2 threads" "$mcq" $small --threads 2 -o t2.png
cases=$((cases + 1))
cmp -s "$work/t1.png" "$work/t2.png" || fail "1 and 2 threads wrote different images"
run 0 "other seed" "$mcq" $small --threads 2 --seed 9 -o t3.png
cases=$((cases + 1))
cmp -s "$work/t1.png" "$work/t3.png" && fail "seeds 1 and 9 wrote the same image"


# AOVs: files beside -o without --exr; --set, --surface, views, furnace, depth.
run 0 "aov files" "$mcq" $small --aov diffuse,clearcoat -o b.png
exists b.diffuse.png "aov files"
exists b.clearcoat.png "aov files"
# The subsurface comparison grid (examples/subsurface_grid.sh) and its AOV.
run 0 "subsurface grid" "$ROOT/examples/subsurface/marble_models.mtl" --scene grid \
    --size 50x10 --spp 2 --aov subsurface -o g.png
exists g.png "subsurface grid"
exists g.subsurface.png "subsurface grid"
# --subsurface: the BSSRDF and the Lambert equivalent render differently; a
# bad word is a usage error.
run 0 "subsurface bssrdf" "$ROOT/stdlib_materials/Marble.mtl" $small --subsurface bssrdf \
    --set subsurfaceDmfp=0.3 -o s1.png
run 0 "subsurface lambert" "$ROOT/stdlib_materials/Marble.mtl" $small --subsurface lambert \
    --set subsurfaceDmfp=0.3 -o s2.png
cases=$((cases + 1))
cmp -s "$work/s1.png" "$work/s2.png" && fail "--subsurface bssrdf and lambert wrote the same image"
run 2 "subsurface word" "$mcq" $small --subsurface wax -o x.png
says "--subsurface expects 'auto', 'bssrdf' or 'lambert', got 'wax'" "subsurface word"
run 0 "aov all in the EXR" "$mcq" $small --aov all --exr c.exr
run 0 "options" "$mcq" $small --surface McQueenPaint --set diffuseGain=0.5 \
    --view sRGB/ACES --env furnace --max-depth 3 -o d.png
exists d.png "options"
clean

# Layer masks: EXR layers mask.NAME (NAME.2 for a material's second layer),
# OUT.mask.NAME.png files, and none for a .mtlb block, which keeps no layers.
# has_layer FILE LAYER DESCRIPTION: the EXR header names channel LAYER.R.
has_layer() {
    cases=$((cases + 1))
    grep -qaF -- "$2.R" "$work/$1" || fail "$3: $1 has no layer $2"
}
run 0 "aov mask in the EXR" two.mtl $small --aov mask --exr m.exr
exists m.exr "aov mask in the EXR"
has_layer m.exr mask.B "aov mask in the EXR"
has_layer m.exr mask.A "aov mask in the EXR"
has_layer m.exr mask.B.2 "aov mask in the EXR"
cases=$((cases + 1))
grep -qaF "diffuse.R" "$work/m.exr" && fail "aov mask: the EXR has a lobe layer"
run 0 "aov all has the masks" two.mtl $small --aov all --exr a.exr
has_layer a.exr diffuse "aov all has the masks"
has_layer a.exr mask.B.2 "aov all has the masks"
run 0 "one mask file" two.mtl $small --aov specular,mask.B.2 -o n.png
exists n.mask.B.2.png "one mask file"
exists n.specular.png "one mask file"
cases=$((cases + 1))
[ -e "$work/n.mask.A.png" ] && fail "one mask file: n.mask.A.png was written"
run 1 "unknown mask" two.mtl $small --aov mask.C -o x.png
says "no layer mask 'mask.C'" "unknown mask"
says "mask.B.2" "unknown mask"
run 2 "mask on a contact sheet" two.mtl $small --scene grid --aov mask -o x.png
cases=$((cases + 1))
(cd "$work" && exec "$MTL" compile two.mtl -o two.mtlb) >"$work/out" 2>"$work/err" ||
    fail "compile two.mtl: exit status $?"
run 1 "aov mask of a .mtlb" two.mtlb $small --aov mask --exr x.exr
says "keeps no layers" "aov mask of a .mtlb"
run 0 "aov all of a .mtlb" two.mtlb $small --aov all --exr y.exr
has_layer y.exr diffuse "aov all of a .mtlb"
clean
absent "layer masks"

# The contact sheet: a folder, and the stdlib keyword.
mkdir -p "$work/sheet"
cp "$ROOT/stdlib_materials/Plastic.mtl" "$ROOT/stdlib_materials/Rubber.mtl" "$work/sheet/"
run 0 "grid of a folder" sheet --scene grid --size 40x20 --spp 1 -o g.png
exists g.png "grid of a folder"
run 0 "grid of the stdlib" stdlib --scene grid --size 48x36 --spp 1 -o s.png
exists s.png "grid of the stdlib"
run 2 "grid with --surface" "$mcq" --scene grid --surface McQueen -o g.png
clean

# Hair: a hair material renders on the ball of fibres by default and with
# --scene hair, the same for 1 and 2 threads; --shadows off; is left out of a
# contact sheet with a note; bad combinations are errors with nothing written.
blond=$ROOT/stdlib_materials/Blond.mtl
run 0 "hair by default" "$blond" $small --threads 1 -o h1.png --exr h1.exr
exists h1.png "hair by default"
exists h1.exr "hair by default"
run 0 "hair scene" "$blond" $small --scene hair --threads 2 -o h2.png
cases=$((cases + 1))
cmp -s "$work/h1.png" "$work/h2.png" || fail "hair: 1 and 2 threads (or the default scene) differ"
run 0 "hair without shadows" "$blond" $small --shadows off -o h3.png
cases=$((cases + 1))
cmp -s "$work/h1.png" "$work/h3.png" && fail "hair: --shadows off changed nothing"
mkdir -p "$work/sheet"
cp "$blond" "$ROOT/stdlib_materials/Plastic.mtl" "$work/sheet/"
run 0 "hair left out of a grid" sheet --scene grid --size 40x20 --spp 1 -o g.png
says "hair surface 'Blond' left out of the grid" "hair left out of a grid"
rm -f "$work/sheet/Blond.mtl" "$work/sheet/Plastic.mtl"
clean
run 1 "surface in the hair scene" "$mcq" $small --scene hair -o x.png --exr x.exr
says "is not hair" "surface in the hair scene"
run 1 "hair with aovs" "$blond" $small --aov diffuse -o x.png --exr x.exr
says "renders no --aov" "hair with aovs"
run 1 "hair with masks" "$blond" $small --aov mask -o x.png
run 2 "bad --shadows" "$blond" $small --shadows maybe -o x.png
says "--shadows expects 'on' or 'off'" "bad --shadows"
run 1 "hair eval" "$blond" $small -o x.png --env nowhere.exr
absent "hair bad input"
cases=$((cases + 1))
"$MTL" eval "$blond" --wo 0,0,1 --wi 0,0,1 >"$work/out" 2>"$work/err"
[ $? -eq 1 ] || fail "mtl eval of a hair block: expected exit 1"
says "is hair; 'mtl eval' evaluates surface BSDFs" "mtl eval of a hair block"

# Bad input: a clear message, the right status, nothing written.
run 1 "missing environment" "$mcq" $small --env nowhere.exr -o x.png --exr x.exr
says "nowhere.exr" "missing environment"
absent "missing environment"
printf 'not an image' >"$work/bad.hdr"
run 1 "unreadable environment" "$mcq" $small --env bad.hdr -o x.png
says "bad.hdr" "unreadable environment"
rm -f "$work/bad.hdr"
run 1 "unknown view" "$mcq" $small --view sRGB/Bogus -o x.png --exr x.exr
says "Bogus" "unknown view"
absent "unknown view"
run 2 "view without display" "$mcq" $small --view Standard -o x.png
run 1 "unwritable output" "$mcq" $small -o nowhere/x.png --exr x.exr
says "nowhere" "unwritable output"
absent "unwritable output"
run 1 "output is a folder" "$mcq" $small -o sheet --exr x.exr
absent "output is a folder"
run 2 "zero spp" "$mcq" --spp 0 -o x.png
says "--spp" "zero spp"
run 2 "zero size" "$mcq" --size 0x16 -o x.png
says "--size" "zero size"
run 2 "bad size" "$mcq" --size 16 -o x.png
run 2 "unknown lobe" "$mcq" --aov diffuse,specualr -o x.png
says "did you mean 'specular'" "unknown lobe"
run 2 "unknown scene" "$mcq" --scene cube -o x.png
run 2 "no output" "$mcq" $small
run 2 "-o an EXR" "$mcq" $small -o x.exr
run 1 "compile error" "$work/nothing.mtl" $small -o x.png
absent "bad input"

# Ctrl-C: exit 130, nothing written.
cases=$((cases + 1))
(cd "$work" && exec "$MTL" preview white.mtl --size 64x64 --spp 1000000 --threads 2 \
    -o i.png --exr i.exr) >"$work/out" 2>"$work/err" &
pid=$!
# An asynchronous command of a non-interactive shell starts with SIGINT
# ignored, so signals sent before mtl installs its handler are lost: send one
# every half second until it has ended (at most 60).
tries=0
while kill -0 $pid 2>/dev/null && ! grep -q interrupted "$work/err" && [ $tries -lt 60 ]; do
    sleep 0.5
    kill -INT $pid 2>/dev/null
    tries=$((tries + 1))
done
wait $pid
status=$?
[ "$status" -eq 130 ] || fail "interrupted render: exit status $status, expected 130"
says "interrupted" "interrupted render"
absent "interrupted render"

echo "test_preview_cli: $cases checks, $failures failed"
[ "$failures" -eq 0 ]
