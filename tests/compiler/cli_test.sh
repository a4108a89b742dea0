#!/bin/sh
# tests/compiler/cli_test.sh - the `mtl` command line: exit statuses (0 success,
# 1 bad input, 2 bad usage), help for every command, -o and `mtl info` round
# trips, failed compiles that leave files alone, --set, -I, --stdlib, --Werror.
#
# Usage: cli_test.sh MTL_EXECUTABLE SOURCE_ROOT
# Every failing case is printed with its command and stderr; the script exits
# 1 when any case failed.
set -u

cli_name=cli
. "$(dirname "$0")/cli_lib.sh"
mkdir "$work/inc" "$work/std"

# ------------------------------------------------------------- fixtures --

cat >"$work/good.mtl" <<'EOF'
// Two materials and two surfaces.
material Base {
    param color tint = rgb(0.5, 0.2, 0.1) "Base colour";
    param float rough = 0.4 [0, 1] "Specular roughness";
    diffuse {
        diffuseGain = 1;
        diffuseColor = tint;
    }
    specular {
        specularFaceColor = rgb(0.04);
        specularEdgeColor = rgb(1);
        specularRoughness = rough;
    }
}

material Coat {
    clearcoat {
        clearcoatFaceColor = rgb(0.04);
        clearcoatEdgeColor = rgb(1);
        clearcoatRoughness = 0.05;
    }
}

surface First = Coat mask 0.5 over Base { rough: 0.3 };

surface Second {
    layers {
        Base { tint: rgb(0.1, 0.3, 0.6) };
        Coat mask 1;
    }
}
EOF

cat >"$work/bad.mtl" <<'EOF'
material Bad {
    specular {
        specularRoughnes = 0.2;
    }
}
EOF

cat >"$work/warn.mtl" <<'EOF'
material Plain {
    param float rough = 0.4 [0, 1];
    specular {
        specularFaceColor = rgb(0.04);
        specularRoughness = rough;
    }
}

surface TooRough = Plain { rough: 1.5 };
EOF

cat >"$work/single.mtl" <<'EOF'
material OnlyOne {
    diffuse { diffuseGain = 0.8; }
}
EOF

cat >"$work/inc/CliLib.mtl" <<'EOF'
material CliLib {
    diffuse { diffuseGain = 0.5; }
}
EOF

cat >"$work/uses_import.mtl" <<'EOF'
import "CliLib.mtl";
surface FromImport = CliLib;
EOF

cat >"$work/std/CliStd.mtl" <<'EOF'
material CliStd {
    diffuse { diffuseGain = 0.25; }
}
EOF

cat >"$work/uses_std.mtl" <<'EOF'
import "CliStd.mtl";
surface FromStdlib = CliStd;
EOF

cp "$work/good.mtl" "$work/-dash.mtl"

# ----------------------------------------------------------------- help --

if run 0 "--help" --help; then
    has "$logs/out" "Usage: mtl" "--help"
    for name in check compile info help; do has "$logs/out" "$name" "--help lists $name"; done
    empty "$logs/err" "--help"
    keep main_help
    run 0 "-h" -h && same "$logs/out" "$logs/main_help" "-h is --help"
    run 0 "help" help && same "$logs/out" "$logs/main_help" "help is --help"
fi

for name in check compile info help; do
    if run 0 "$name --help" "$name" --help; then
        has "$logs/out" "Usage: mtl $name" "$name --help"
        empty "$logs/err" "$name --help"
        keep "help_$name"
        run 0 "help $name" help "$name" && same "$logs/out" "$logs/help_$name" "help $name"
        run 0 "$name -h" "$name" -h && same "$logs/out" "$logs/help_$name" "$name -h"
    fi
done

for option in --surface -o --output --json -I --set --Werror --stdlib; do
    has "$logs/help_compile" "$option" "compile --help mentions $option"
done

run 0 "--version" --version && has_re "$logs/out" '^mtl [0-9]' "--version"
run 2 "help for an unknown command" help frobnicate

# ---------------------------------------------------------------- usage --

run 2 "no arguments" && empty "$logs/out" "no arguments"
if run 2 "unknown command" compil good.mtl; then
    has "$logs/err" "mtl: error: unknown command 'compil'; did you mean 'compile'?" "unknown command"
    has "$logs/err" "Try 'mtl --help'." "unknown command"
fi
run 2 "unknown command, nothing near" frobnicate
run 2 "unknown top-level option" --bogus
if run 2 "unknown option" compile --jsno good.mtl; then
    has "$logs/err" "mtl: error: unknown option '--jsno'; did you mean '--json'?" "unknown option"
    has "$logs/err" "Try 'mtl compile --help'." "unknown option"
    empty "$logs/out" "unknown option"
fi
run 2 "unknown option after FILE" compile good.mtl --surfcae First &&
    has "$logs/err" "did you mean '--surface'?" "unknown option after FILE"
run 2 "unknown short option" compile -x good.mtl
run 2 "single-dash long option" compile -json good.mtl &&
    has "$logs/err" "did you mean '--json'?" "single-dash long option"
run 2 "option of another command" check --json good.mtl
run 2 "option of another command" info --set diffuseGain=1 good.mtlb
run 2 "value given to a flag" compile --json=yes good.mtl
run 2 "-o without a value" compile good.mtl -o
run 2 "--surface without a value" compile good.mtl --surface
run 2 "compile without FILE" compile
run 2 "compile with two FILEs" compile good.mtl single.mtl
run 2 "check without FILE" check
run 2 "info without FILE" info
run 2 "info with two FILEs" info a.mtlb b.mtlb
run 2 "--set without '='" compile good.mtl --set diffuseGain
run 2 "--set without a name" compile good.mtl --set =1
run 2 "--set without a value" compile good.mtl --set

# ---------------------------------------------------------------- check --

if run 0 "check a good file" check good.mtl; then
    empty "$logs/out" "check a good file"
    empty "$logs/err" "check a good file"
fi
run 0 "check several good files" check good.mtl single.mtl warn.mtl
if run 1 "check a bad file" check bad.mtl; then
    has "$logs/err" "bad.mtl:3:9: error:" "check a bad file"
    has "$logs/err" "specularRoughnes" "check a bad file"
    empty "$logs/out" "check a bad file"
fi
run 1 "check a good and a bad file" check good.mtl bad.mtl && has "$logs/err" "bad.mtl:3:" "good, bad"
run 1 "check a bad and a good file" check bad.mtl good.mtl
run 1 "check a missing file" check missing.mtl && has "$logs/err" "missing.mtl" "check a missing file"
run 0 "check with a warning" check warn.mtl && has "$logs/err" "warning:" "check with a warning"
run 1 "check --Werror with a warning" check --Werror warn.mtl
run 0 "check a material-only file" check single.mtl

# -------------------------------------------------------------- compile --

if run 0 "compile --json" compile good.mtl --json; then
    has "$logs/out" "mtl-block" "compile --json"
    has "$logs/out" "First" "compile --json names the first surface"
    keep first.json
fi
run 0 "compile prints JSON by default" compile good.mtl &&
    same "$logs/out" "$logs/first.json" "default output is --json"
if run 0 "compile -o" compile good.mtl -o good.mtlb; then
    empty "$logs/out" "compile -o prints nothing"
    exists "$work/good.mtlb" "compile -o"
fi
run 0 "info reads the block back" info good.mtlb &&
    same "$logs/out" "$logs/first.json" "info of -o output equals --json"
run 0 "options before FILE" compile -o before.mtlb --json good.mtl &&
    same "$logs/out" "$logs/first.json" "-o with --json prints the JSON too"
same "$work/before.mtlb" "$work/good.mtlb" "options before FILE write the same block"
run 0 "--output=OUT" compile --output=eq.mtlb good.mtl
same "$work/eq.mtlb" "$work/good.mtlb" "--output=OUT"
# -o onto what is not a regular file: a FIFO (as /dev/null, a character
# device, would be) is written into, not replaced by a renamed temporary
# file; a symbolic link is written through and stays a link.
mkfifo "$work/pipe.mtlb"
timeout 20 cat "$work/pipe.mtlb" >"$work/piped.mtlb" &
reader=$!
run 0 "compile -o FIFO" compile good.mtl -o pipe.mtlb
wait "$reader"
same "$work/piped.mtlb" "$work/good.mtlb" "compile -o FIFO: the block came through the pipe"
cases=$((cases + 1))
[ -p "$work/pipe.mtlb" ] || fail "compile -o FIFO: the FIFO was replaced by a file"
cp "$work/eq.mtlb" "$work/target.mtlb"
printf 'junk' >"$work/target.mtlb"
ln -s target.mtlb "$work/link.mtlb"
run 0 "compile -o LINK" compile good.mtl -o link.mtlb
same "$work/target.mtlb" "$work/good.mtlb" "compile -o LINK: the link's file was replaced"
cases=$((cases + 1))
[ -L "$work/link.mtlb" ] || fail "compile -o LINK: the link was replaced by a file"
run 0 "-oOUT" compile -oattached.mtlb good.mtl
same "$work/attached.mtlb" "$work/good.mtlb" "-oOUT"
run 0 "-- ends the options" compile -- -dash.mtl &&
    has "$logs/out" "First" "-- ends the options"

run 0 "--surface of the first" compile good.mtl --surface First &&
    same "$logs/out" "$logs/first.json" "--surface of the first surface"
if run 0 "--surface NAME" compile good.mtl --surface Second; then
    differ "$logs/out" "$logs/first.json" "--surface picks another surface"
    has "$logs/out" "Second" "--surface NAME"
    keep second.json
fi
run 0 "--surface=NAME" compile --surface=Second good.mtl &&
    same "$logs/out" "$logs/second.json" "--surface=NAME"
run 1 "--surface of no surface" compile good.mtl --surface Nope && has "$logs/err" "Nope" "--surface Nope"
run 0 "compile a material-only file" compile single.mtl && has "$logs/out" "mtl-block" "material-only"

if run 1 "compile a bad file" compile bad.mtl; then
    has "$logs/err" "bad.mtl:3:9: error:" "compile a bad file"
    empty "$logs/out" "compile a bad file prints no JSON"
fi
run 1 "compile a missing file" compile missing.mtl

# Failed compiles leave the output alone and leave no stray files.
cp "$work/good.mtlb" "$logs/kept.mtlb"
ls -a "$work" >"$logs/ls_before"
run 1 "failed compile over an existing -o" compile bad.mtl -o good.mtlb
same "$work/good.mtlb" "$logs/kept.mtlb" "a failed compile leaves the existing output untouched"
run 1 "failed compile to a new -o" compile bad.mtl -o new.mtlb
absent "$work/new.mtlb" "a failed compile writes no output"
run 1 "failed --set over an existing -o" compile good.mtl -o good.mtlb --set diffuseGain=oops
same "$work/good.mtlb" "$logs/kept.mtlb" "a failed --set leaves the existing output untouched"
run 1 "--Werror over an existing -o" compile warn.mtl --Werror -o good.mtlb
same "$work/good.mtlb" "$logs/kept.mtlb" "--Werror leaves the existing output untouched"
run 1 "-o into a missing folder" compile good.mtl -o no/such/folder/out.mtlb &&
    has "$logs/err" "mtl: error:" "-o into a missing folder"
ls -a "$work" >"$logs/ls_after"
same "$logs/ls_before" "$logs/ls_after" "failed compiles leave no files behind"

# ------------------------------------------------------------------ --set --

if run 0 "--set" compile good.mtl --json --set diffuseGain=0.5; then
    differ "$logs/out" "$logs/first.json" "--set changes the block"
    has_re "$logs/out" '"diffuseGain":[[:space:]]*0\.50*([^0-9]|$)' "--set diffuseGain=0.5"
    empty "$logs/err" "--set in range warns nothing"
    keep set.json
fi
run 0 "--set=NAME=VALUE" compile good.mtl --set=diffuseGain=0.5 &&
    same "$logs/out" "$logs/set.json" "--set=NAME=VALUE"
run 0 "--set applies in order" compile good.mtl --set diffuseGain=0.25 --set diffuseGain=0.5 &&
    same "$logs/out" "$logs/set.json" "the last --set of a name wins"
run 0 "--set with -o" compile good.mtl --set diffuseGain=0.5 -o set.mtlb
run 0 "info of a --set block" info set.mtlb && same "$logs/out" "$logs/set.json" "--set with -o"
run 0 "--set a colour" compile good.mtl --set diffuseColor=0.1,0.2,0.3
run 0 "--set a colour from a number" compile good.mtl --set diffuseColor=0.5
run 0 "--set an enum" compile good.mtl --set specularModelType=beckmann
if run 1 "--set a bad number" compile good.mtl --set diffuseGain=abc; then
    has "$logs/err" "mtl: error: --set diffuseGain=abc: " "--set a bad number"
    empty "$logs/out" "a failed --set prints no JSON"
fi
run 1 "--set an unknown parameter" compile good.mtl --set noSuchParameter=1 &&
    has "$logs/err" "mtl: error: --set noSuchParameter=1: " "--set an unknown parameter"
run 1 "--set an impossible value" compile good.mtl --set diffuseGain=-1
run 1 "--set an unknown enum word" compile good.mtl --set specularModelType=phong
run 1 "--set a colour with two channels" compile good.mtl --set diffuseColor=0.1,0.2
run 0 "--set a clamped value" compile good.mtl --set diffuseGain=2 &&
    has "$logs/err" "--set diffuseGain=2" "--set a clamped value warns"
run 1 "--set a clamped value with --Werror" compile good.mtl --Werror --set diffuseGain=2

# ------------------------------------------------- warnings, -I, --stdlib --

if run 0 "compile with a warning" compile warn.mtl; then
    has "$logs/err" "warning:" "compile with a warning"
    has "$logs/out" "mtl-block" "a warning still produces the block"
fi
run 1 "compile --Werror with a warning" compile --Werror warn.mtl

run 1 "import not found without -I" compile uses_import.mtl
run 0 "-I DIR" compile uses_import.mtl -I inc
run 0 "-IDIR" compile -Iinc uses_import.mtl
run 0 "--include=DIR" compile --include=inc uses_import.mtl
run 0 "-I repeated" compile -I std -I inc uses_import.mtl
run 0 "check -I DIR" check -I inc uses_import.mtl

run 1 "stdlib import not found" compile uses_std.mtl --stdlib inc
run 0 "--stdlib DIR" compile uses_std.mtl --stdlib std
run 0 "--stdlib=DIR" compile --stdlib="$work/std" uses_std.mtl
MTL_STDLIB_DIR=$work/std
export MTL_STDLIB_DIR
run 0 "MTL_STDLIB_DIR" compile uses_std.mtl
unset MTL_STDLIB_DIR

# ----------------------------------------------------------------- info --

run 1 "info of a text file" info good.mtl && has "$logs/err" "mtl: error:" "info of a text file"
run 1 "info of a missing file" info missing.mtlb && has "$logs/err" "mtl: error:" "info missing"
head -c 30 "$work/good.mtlb" >"$work/truncated.mtlb"
run 1 "info of a truncated block" info truncated.mtlb
cp "$work/good.mtlb" "$work/corrupt.mtlb"
printf 'X' | dd of="$work/corrupt.mtlb" bs=1 seek=60 conv=notrunc 2>/dev/null
run 1 "info of a corrupted block" info corrupt.mtlb
: >"$work/empty.mtlb"
run 1 "info of an empty file" info empty.mtlb

# ------------------------------------------------ stdout errors, examples --

if [ -w /dev/full ]; then
    cases=$((cases + 1))
    (cd "$work" && exec "$MTL" compile good.mtl) >/dev/full 2>"$logs/err"
    status=$?
    [ "$status" -eq 1 ] || fail "JSON to a full disk: exit status $status, expected 1"
fi

if [ -f "$ROOT/examples/mcqueen_constant.mtl" ]; then
    run 0 "compile examples/mcqueen_constant.mtl" compile "$ROOT/examples/mcqueen_constant.mtl" \
        --stdlib "$ROOT/stdlib_materials" && has "$logs/out" "McQueen" "mcqueen"
else
    echo "note: $ROOT/examples/mcqueen_constant.mtl not found; skipped"
fi

echo "cli: $cases cases, $failures failed"
[ "$failures" -eq 0 ]
