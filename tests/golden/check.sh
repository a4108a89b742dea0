#!/bin/sh
# Golden tests of the compiler, run from the source root so paths are stable.
#   check.sh MTL ROOT json     every stdlib material and example -> tests/golden/*.json
#   check.sh MTL ROOT bad      every tests/bad/*.mtl -> its .expected diagnostics and exit code
#   check.sh MTL ROOT update   rewrite the expected files from the current compiler
# A case fails when the output differs; the diff is printed.
set -u
MTL=$1
ROOT=$2
MODE=$3
cd "$ROOT" || exit 1
fails=0
cases=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

golden_name() { # stdlib_materials/Metal.mtl -> tests/golden/stdlib_materials-Metal.json
    echo "tests/golden/$(dirname "$1" | tr / -)-$(basename "$1" .mtl).json"
}

# The texture paths a block records are absolute: print them from the root.
HERE=$(pwd -P)
run_json() { # FILE OUT
    "$MTL" compile "$1" --json --stdlib stdlib_materials >"$2.raw" 2>"$2.err" || return 1
    sed "s|$HERE/||g" "$2.raw" >"$2"
}

run_bad() { # FILE OUT: stderr of mtl check, then the exit code
    "$MTL" check "$1" --stdlib stdlib_materials >/dev/null 2>"$2"
    echo "exit $?" >>"$2"
}

compare() { # EXPECTED ACTUAL NAME
    cases=$((cases + 1))
    if [ ! -f "$1" ]; then
        echo "FAIL $3: no expected file $1 (run: tests/golden/check.sh $MTL . update)"
        fails=$((fails + 1))
    elif ! diff -u "$1" "$2" >"$tmp/diff"; then
        echo "FAIL $3"
        cat "$tmp/diff"
        fails=$((fails + 1))
    fi
}

if [ "$MODE" = json ] || [ "$MODE" = update ]; then
    # examples/mcqueen.mtl reads textures that mtl texgen makes in build/textures
    sh examples/mcqueen_textures.sh "$MTL" build/textures 2>/dev/null ||
        { echo "FAIL: cannot make the textures of examples/mcqueen.mtl"; fails=$((fails + 1)); }
    for f in stdlib_materials/*.mtl examples/*.mtl; do
        out=$tmp/out.json
        if ! run_json "$f" "$out"; then
            echo "FAIL $f: compile failed"; cat "$out.err"; fails=$((fails + 1)); cases=$((cases + 1))
            continue
        fi
        if [ "$MODE" = update ]; then cp "$out" "$(golden_name "$f")"; else compare "$(golden_name "$f")" "$out" "$f"; fi
    done
fi
if [ "$MODE" = bad ] || [ "$MODE" = update ]; then
    for f in tests/bad/*.mtl; do
        out=$tmp/out.txt
        run_bad "$f" "$out"
        exp="${f%.mtl}.expected"
        if [ "$MODE" = update ]; then cp "$out" "$exp"; else compare "$exp" "$out" "$f"; fi
        want="exit 1"
        case "$f" in *_warn_*) want="exit 0" ;; esac   # warnings only: still compiles
        if [ "$(tail -n 1 "$out")" != "$want" ]; then
            echo "FAIL $f: expected $want, got $(tail -n 1 "$out")"; fails=$((fails + 1))
        fi
    done
fi
[ "$MODE" = update ] && { echo "updated"; exit 0; }
echo "$MODE: $cases cases, $fails failed"
[ "$cases" -gt 0 ] && [ "$fails" -eq 0 ]
