#!/bin/sh
# tests/compiler/cli_bsdf_test.sh - the BSDF commands of `mtl`: `mtl eval`,
# `mtl albedo` and `mtl bench`. Exit statuses (0 success, 1 bad input, 2 bad
# usage); `mtl eval` of a white Lambert (f = 1/pi at every pair above the
# surface, pdf = mu_i/pi, reverse pdf = mu_o/pi) from .mtl and .mtlb; the
# directional albedo of a white Lambert, 1.000 +- 0.002 with both estimators;
# determinism for a seed; a short benchmark run.
#
# Usage: cli_bsdf_test.sh MTL_EXECUTABLE SOURCE_ROOT
# Every failing case is printed with its command and output; the script exits
# 1 when any case failed.
set -u

cli_name=cli-bsdf
. "$(dirname "$0")/cli_lib.sh"

# field KEY N: field N of the line of $logs/out whose first field is KEY.
field() {
    awk -v key="$1" -v n="$2" '$1 == key { print $n; exit }' "$logs/out"
}

# near VALUE EXPECTED TOLERANCE DESCRIPTION: |VALUE - EXPECTED| <= TOLERANCE.
near() {
    cases=$((cases + 1))
    if ! awk -v v="$1" -v e="$2" -v t="$3" 'BEGIN {
            if (v == "" || v + 0 != v + 0) exit 1
            d = v - e; if (d < 0) d = -d; exit !(d <= t) }'; then
        fail "$4: got '$1', expected $2 +- $3"
        show stdout "$logs/out"
    fi
}

# ------------------------------------------------------------- fixtures --

cat >"$work/lambert.mtl" <<'EOF'
// A white Lambertian reflector: f = 1/pi, albedo 1.
material WhiteLambert {
    diffuse {
        diffuseGain = 1;
        diffuseColor = rgb(1);
    }
}
EOF

cat >"$work/two.mtl" <<'EOF'
material Grey {
    diffuse { diffuseGain = 1; diffuseColor = rgb(0.5); }
}
material White {
    diffuse { diffuseGain = 1; diffuseColor = rgb(1); }
}
surface GreySurface = Grey;
surface WhiteSurface = White;
EOF

printf 'material Broken {\n    diffuse { diffuseGian = 1; }\n}\n' >"$work/bad.mtl"

INV_PI=0.318309886

# ----------------------------------------------------------------- help --

if run 0 "help lists the BSDF commands" --help; then
    for name in eval albedo bench; do has "$logs/out" "$name" "--help lists $name"; done
fi
if run 0 "eval --help" eval --help; then
    has "$logs/out" "--wo X,Y,Z" "eval --help shows --wo"
    has "$logs/out" "--wi X,Y,Z" "eval --help shows --wi"
fi
if run 0 "albedo --help" albedo --help; then
    has "$logs/out" "--estimator" "albedo --help shows --estimator"
fi
if run 0 "bench --help" bench --help; then
    has "$logs/out" "--repeat N" "bench --help shows --repeat"
fi

# ----------------------------------------------------------------- eval --

# (wo, wi, mu_i, mu_o): unnormalised input; the tool normalises both.
for pair in "0,0,1 0,0,1 1 1" "0,0,1 0.6,0,0.8 0.8 1" "1,1,1 0.3,-0.2,0.5 0.811107106 0.577350269" \
            "0.2,0.9,0.1 -3,-1,2 0.534522484 0.107832773" "0,0,2 0.99,0,0.01 0.0101005 1"; do
    set -- $pair
    if run 0 "eval Lambert wo=$1 wi=$2" eval lambert.mtl --wo "$1" --wi "$2"; then
        near "$(field value 2)" $INV_PI 1e-6 "Lambert value (red) at wo=$1 wi=$2"
        near "$(field value 4)" $INV_PI 1e-6 "Lambert value (blue) at wo=$1 wi=$2"
        near "$(field pdf 2)" "$(awk -v m="$3" 'BEGIN { print m / 3.14159265358979 }')" 1e-6 \
            "Lambert pdf = mu_i/pi at wo=$1 wi=$2"
        near "$(field pdf_reverse 2)" "$(awk -v m="$4" 'BEGIN { print m / 3.14159265358979 }')" \
            1e-6 "Lambert reverse pdf = mu_o/pi at wo=$1 wi=$2"
        near "$(field lobe 3)" $INV_PI 1e-6 "Lambert diffuse lobe value at wo=$1 wi=$2"
        has "$logs/out" "surface      WhiteLambert" "eval names the surface"
    fi
done

if run 0 "eval Lambert below the surface" eval lambert.mtl --wo 0,0,1 --wi 0.3,0,-1; then
    near "$(field value 2)" 0 0 "no reflection into the lower hemisphere"
    near "$(field pdf 2)" 0 0 "no pdf in the lower hemisphere"
fi
if run 0 "eval --set" eval lambert.mtl --wo 0,0,1 --wi 0,1,1 --set diffuseColor=0.25,0.5,1; then
    near "$(field value 2)" "$(awk -v p=$INV_PI 'BEGIN { print p / 4 }')" 1e-6 "--set red"
    near "$(field value 3)" "$(awk -v p=$INV_PI 'BEGIN { print p / 2 }')" 1e-6 "--set green"
fi
if run 0 "eval --json" eval lambert.mtl --wo 0,0,1 --wi 0,0,1 --json; then
    has "$logs/out" '"pdfReverse": 0.318309' "eval --json has pdfReverse"
    has "$logs/out" '"diffuse": {"value": [0.318309' "eval --json has the lobe value"
    keep eval_json
fi
if run 0 "compile the Lambert to a block" compile lambert.mtl -o lambert.mtlb &&
   run 0 "eval a .mtlb block" eval lambert.mtlb --wo 0,0,1 --wi 0,0,1 --json; then
    same "$logs/eval_json" "$logs/out" "eval of the .mtlb equals eval of the .mtl"
fi
if run 0 "eval --surface" eval two.mtl --surface WhiteSurface --wo 0,0,1 --wi 0,0,1; then
    near "$(field value 2)" $INV_PI 1e-6 "--surface picks the white surface"
fi
if run 0 "eval the first surface" eval two.mtl --wo 0,0,1 --wi 0,0,1; then
    near "$(field value 2)" "$(awk -v p=$INV_PI 'BEGIN { print p / 2 }')" 1e-6 \
        "without --surface the first (grey) surface"
fi

run 2 "eval without --wo" eval lambert.mtl --wi 0,0,1
run 2 "eval without --wi" eval lambert.mtl --wo 0,0,1
run 2 "eval --wo with two numbers" eval lambert.mtl --wo 0,1 --wi 0,0,1
run 2 "eval --wo with four numbers" eval lambert.mtl --wo 0,0,1,1 --wi 0,0,1
run 2 "eval --wo zero vector" eval lambert.mtl --wo 0,0,0 --wi 0,0,1
run 2 "eval --wi not a number" eval lambert.mtl --wo 0,0,1 --wi a,b,c
run 2 "eval --wi nan" eval lambert.mtl --wo 0,0,1 --wi nan,0,1
run 2 "eval without a file" eval --wo 0,0,1 --wi 0,0,1
run 2 "eval with two files" eval lambert.mtl two.mtl --wo 0,0,1 --wi 0,0,1
run 2 "eval with an albedo option" eval lambert.mtl --wo 0,0,1 --wi 0,0,1 --mu 0.5
run 2 "eval --set without =" eval lambert.mtl --wo 0,0,1 --wi 0,0,1 --set diffuseColor
run 1 "eval a missing file" eval missing.mtl --wo 0,0,1 --wi 0,0,1
run 1 "eval a missing block" eval missing.mtlb --wo 0,0,1 --wi 0,0,1
run 1 "eval a file with errors" eval bad.mtl --wo 0,0,1 --wi 0,0,1
run 1 "eval an unknown --set parameter" eval lambert.mtl --wo 0,0,1 --wi 0,0,1 --set nope=1
run 1 "eval an unknown --surface" eval two.mtl --surface Nope --wo 0,0,1 --wi 0,0,1

# --------------------------------------------------------------- albedo --

for mu in 1 0.5 0.05; do
    if run 0 "albedo Lambert bsdf mu=$mu" albedo lambert.mtl --mu $mu --samples 200000; then
        near "$(field total 2)" 1 0.002 "white Lambert albedo (bsdf estimator) at mu=$mu"
        near "$(field transmission 2)" 0 0 "white Lambert transmits nothing at mu=$mu"
    fi
done
if run 0 "albedo Lambert bsdf default samples" albedo lambert.mtl --mu 0.5; then
    near "$(field total 2)" 1 0.002 "white Lambert albedo, 1e6 BSDF samples (red)"
    near "$(field total 8)" 1 0.002 "white Lambert albedo, 1e6 BSDF samples (blue)"
    near "$(field reflection 2)" 1 0.002 "white Lambert reflection, 1e6 BSDF samples"
    has "$logs/out" "estimator    bsdf, 1000000 samples, seed 1" "albedo prints its settings"
fi
# The uniform estimator's standard error is sqrt(5/3 / N): 6.5e-4 at 4e6.
if run 0 "albedo Lambert uniform" albedo lambert.mtl --mu 0.5 --estimator uniform --samples 4e6; then
    near "$(field total 2)" 1 0.002 "white Lambert albedo (uniform estimator)"
    near "$(field total 4)" 0.000645 0.0001 "uniform estimator's standard error"
    keep uniform_1
fi
if run 0 "albedo uniform again" albedo lambert.mtl --mu 0.5 --estimator uniform --samples 4e6; then
    same "$logs/uniform_1" "$logs/out" "albedo is deterministic for a seed"
fi
if run 0 "albedo uniform seed 2" albedo lambert.mtl --mu 0.5 --estimator uniform --samples 4e6 \
       --seed 2; then
    differ "$logs/uniform_1" "$logs/out" "another seed gives other samples"
    near "$(field total 2)" 1 0.002 "white Lambert albedo (uniform estimator, seed 2)"
fi
if run 0 "albedo --json" albedo lambert.mtl --mu 1 --samples 1000 --json; then
    has "$logs/out" '"total": {"value": [1, 1, 1], "stderr": [' "albedo --json total"
    has "$logs/out" '"estimator": "bsdf", "samples": 1000' "albedo --json settings"
fi
if run 0 "albedo of a block with --set" albedo lambert.mtlb --mu 0.5 --samples 1000 \
       --set diffuseColor=0.5; then
    near "$(field total 2)" 0.5 1e-6 "albedo of a grey Lambert"
fi

run 2 "albedo without --mu" albedo lambert.mtl
run 2 "albedo --mu above 1" albedo lambert.mtl --mu 1.5
run 2 "albedo --mu not a number" albedo lambert.mtl --mu half
run 2 "albedo --samples 0" albedo lambert.mtl --mu 0.5 --samples 0
run 2 "albedo --samples fractional" albedo lambert.mtl --mu 0.5 --samples 10.5
run 2 "albedo --samples negative" albedo lambert.mtl --mu 0.5 --samples -5
run 2 "albedo --seed not a number" albedo lambert.mtl --mu 0.5 --seed x
run 2 "albedo unknown estimator" albedo lambert.mtl --mu 0.5 --estimator cosine
run 2 "albedo with an eval option" albedo lambert.mtl --mu 0.5 --wo 0,0,1
run 2 "albedo misspelt option" albedo lambert.mtl --mu 0.5 --sample 10
run 1 "albedo a missing file" albedo missing.mtl --mu 0.5

# ------------------------------------------------------------------ --uv --

# A pattern program sees --uv: a diffuse gain of uv.x is 0 at u = 0 and the
# white Lambert's value at u = 1.
cat >"$work/fade.mtl" <<'EOF'
material Fade { diffuse { diffuseColor = rgb(1); diffuseGain = uv.x; } }
EOF
if run 0 "eval --uv 1,0 of a uv pattern" eval fade.mtl --wo 0,0,1 --wi 0,0,1 --uv 1,0; then
    has "$logs/out" "value        0.318309873 0.318309873 0.318309873" "uv.x = 1: the white Lambert"
fi
if run 0 "eval --uv 0,0 of a uv pattern" eval fade.mtl --wo 0,0,1 --wi 0,0,1 --uv 0,0; then
    has "$logs/out" "value        0 0 0" "uv.x = 0: black"
fi
run 2 "eval --uv with one number" eval fade.mtl --wo 0,0,1 --wi 0,0,1 --uv 0.5
run 2 "eval --uv not a number" eval fade.mtl --wo 0,0,1 --wi 0,0,1 --uv a,b
run 2 "bench --uv" bench --uv 0,0

# ---------------------------------------------------------------- bench --

run 2 "bench with an operand" bench lambert.mtl
run 2 "bench --repeat 0" bench --repeat 0
run 2 "bench --repeat not a number" bench --repeat many
run 2 "bench with an eval option" bench --wo 0,0,1
run 1 "bench with a missing stdlib" bench --stdlib "$work/nowhere"
# The textured McQueen reads the textures examples/mcqueen.sh makes: make them
# (when missing) where examples/mcqueen.mtl looks, so that bench times it.
sh "$ROOT/examples/mcqueen_textures.sh" "$MTL" "$ROOT/build/textures" 2>/dev/null ||
    fail "cannot make the textures of examples/mcqueen.mtl"
if run 0 "bench --repeat 1 --json" bench --repeat 1 --json --stdlib "$ROOT/stdlib_materials"; then
    has "$logs/out" '"machine": {"arch": ' "bench names the machine"
    has "$logs/out" '"command": "mtl bench --repeat 1 --json' "bench echoes its command line"
    has "$logs/out" '"call_floor": ' "bench times the call floor"
    has "$logs/out" '"name": "diffuse (Lambert)", "lobes": 1' "bench times the Lambert"
    has "$logs/out" '"kind": "material", "name": "Plastic"' "bench times the Plastic"
    has "$logs/out" '"name": "McQueen' "bench times McQueen"
    has "$logs/out" '"kind": "textured", "name": "McQueen (mcqueen.mtl), textured", "lobes": 3, "ops": ' \
        "bench times the textured McQueen"
    has "$logs/out" '"texture_lookups": 3' "the textured McQueen looks up 3 textures (sticker, dirt and flakes)"
    has "$logs/out" '"note": ""' "bench left no case out"
fi

printf '%d cases, %d failed\n' "$cases" "$failures"
[ "$failures" -eq 0 ]
