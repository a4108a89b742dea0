#!/bin/sh
# tests/fuzz/run_fuzzers.sh - build the libFuzzer targets in build-fuzz (clang,
# ASan + UBSan, -Dfuzzers=true) and run each for a bounded time from its seeds
# (docs/robustness.md). Prints one "fuzz / TARGET OK|FAIL (N executions)" line
# per target and exits 1 when any target found a crash, a leak, a timeout or
# ran out of memory; the input that did it is left in build-fuzz/artifacts/.
#   sh tests/fuzz/run_fuzzers.sh [SECONDS]      (default 25 per target)
# The corpus each run grows is kept in build-fuzz/corpus/TARGET for the next.
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SECONDS_PER_TARGET=${1:-25}
B=$ROOT/build-fuzz
cd "$ROOT"
if [ ! -f "$B/build.ninja" ]; then
    CC=clang CXX=clang++ meson setup "$B" -Dfuzzers=true -Db_sanitize=address,undefined \
        -Db_lundef=false -Dc_args=-fsanitize=fuzzer-no-link \
        -Dcpp_args=-fsanitize=fuzzer-no-link >/dev/null || exit 1
fi
ninja -C "$B" tests/fuzz/fuzz_parse tests/fuzz/fuzz_compile tests/fuzz/fuzz_pattern \
    tests/runtime/fuzz_block_decode >/dev/null || exit 1
# Block seeds: every example and standard material compiled to a .mtlb, by
# the normal build's mtl (tests/run.sh has built it), else by build-fuzz's.
MTL=$ROOT/build/compiler/mtl
if [ ! -x "$MTL" ]; then
    ninja -C "$B" compiler/mtl >/dev/null || exit 1
    MTL=$B/compiler/mtl
fi
mkdir -p "$B/seeds/blocks" "$B/artifacts"
for f in examples/*.mtl stdlib_materials/*.mtl; do
    n=$(basename "$f" .mtl)
    [ -f "$B/seeds/blocks/$n.mtlb" ] ||
        "$MTL" compile "$f" -o "$B/seeds/blocks/$n.mtlb" >/dev/null 2>&1
done
text="tests/good tests/bad examples stdlib_materials"
status=0
run() { # run NAME EXECUTABLE SEED_DIR...
    name=$1 exe=$2
    shift 2
    mkdir -p "$B/corpus/$name"
    log=$B/fuzz-$name.log
    # The OIIO module's threads and caches are not leaks of ours.
    ASAN_OPTIONS="detect_leaks=1:new_delete_type_mismatch=0" \
    "$exe" "$B/corpus/$name" "$@" -max_total_time="$SECONDS_PER_TARGET" -max_len=16384 \
        -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$B/artifacts/$name-" >"$log" 2>&1
    rc=$?
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    if [ "$rc" -eq 0 ]; then
        echo "fuzz / $name OK (${execs:-?} executions in ${SECONDS_PER_TARGET} s)"
    else
        tail -n 40 "$log"
        echo "fuzz / $name FAIL (exit $rc; the input is in $B/artifacts/; add it to tests/fuzz/regress/)"
        status=1
    fi
}
run fuzz_parse "$B/tests/fuzz/fuzz_parse" $text tests/fuzz/regress/parse
run fuzz_compile "$B/tests/fuzz/fuzz_compile" $text tests/fuzz/regress/compile
run fuzz_pattern "$B/tests/fuzz/fuzz_pattern" tests/fuzz/regress/pattern "$B/seeds/blocks"
run fuzz_block_decode "$B/tests/runtime/fuzz_block_decode" tests/fuzz/regress/block_decode \
    "$B/seeds/blocks"
exit $status
