#!/bin/sh
# Run the whole mtl test suite: install missing packages, build, run every
# meson suite in a normal build and in an AddressSanitizer + UBSan build, the
# shared-block thread test under ThreadSanitizer, the fuzz targets for a
# bounded time (tests/fuzz/run_fuzzers.sh), and print a closing line
# "N passed, N failed".
#   tests/run.sh              both builds
#   tests/run.sh --quick      the normal build only
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
if ! sh .ci/deps.sh; then
    echo "the packages mtl needs could not be installed (.ci/deps.sh)"
    echo "0 passed, 1 failed"
    exit 1
fi
# Kept in a variable: `set -- $counts` below replaces the arguments.
QUICK=0
[ "${1:-}" = "--quick" ] && QUICK=1
BUILDS="build"
[ "$QUICK" -eq 1 ] || BUILDS="build build-sanitize"
passed=0
failed=0
skipped=0
# A build that cannot be set up or built counts as one failure, and the run
# goes on, so that the closing line is printed whatever happens.
build_failed() { # build_failed DIR
    echo "$1: the build failed"
    failed=$((failed + 1))
}
for b in $BUILDS; do
    if [ ! -f "$b/build.ninja" ]; then
        opts=""
        [ "$b" = build-sanitize ] && opts="-Db_sanitize=address,undefined -Db_lundef=false"
        # shellcheck disable=SC2086
        if ! meson setup "$b" $opts >/dev/null; then
            build_failed "$b"
            continue
        fi
    fi
    if ! ninja -C "$b" >/dev/null; then
        build_failed "$b"
        continue
    fi
    # The sanitizer build runs the statistical suite on the same grid with
    # fewer samples (MTL_STAT_SCALE); the plain build runs it in full.
    scale=1
    [ "$b" = build-sanitize ] && scale=0.05
    # OIIO 2.4's TextureSystem::destroy trips new-delete-type-mismatch (an OIIO bug).
    MTL_STAT_SCALE=$scale ASAN_OPTIONS="new_delete_type_mismatch=0:detect_leaks=0:abort_on_error=1" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
        meson test -C "$b" --print-errorlogs --num-processes 2 || true
    counts=$(python3 - "$b/meson-logs/testlog.json" <<'PY'
import json, sys
ok = bad = skip = 0
for line in open(sys.argv[1]):
    line = line.strip()
    if not line:
        continue
    r = json.loads(line).get("result")
    if r in ("OK", "EXPECTEDFAIL"):
        ok += 1
    elif r == "SKIP":
        skip += 1
    else:
        bad += 1
print(ok, bad, skip)
PY
) || counts="0 1 0" # no test log: meson test could not run
    set -- $counts
    passed=$((passed + $1))
    failed=$((failed + $2))
    skipped=$((skipped + $3))
done
# ThreadSanitizer: the shared-block stress test (tests/concurrency) in a
# build of its own; only that test's target is built there.
if [ "$QUICK" -eq 0 ]; then
    if ! { [ -f build-tsan/build.ninja ] ||
           meson setup build-tsan -Db_sanitize=thread -Db_lundef=false >/dev/null; } ||
       ! ninja -C build-tsan tests/concurrency/test_threads >/dev/null; then
        build_failed build-tsan
    elif TSAN_OPTIONS="halt_on_error=1" build-tsan/tests/concurrency/test_threads \
        >build-tsan/test_threads.log 2>&1; then
        echo "tsan / test_threads OK"
        passed=$((passed + 1))
    else
        cat build-tsan/test_threads.log
        echo "tsan / test_threads FAIL"
        failed=$((failed + 1))
    fi
fi
# libFuzzer: each fuzz target for a bounded time (tests/fuzz/run_fuzzers.sh,
# MTL_FUZZ_SECONDS per target, default 15), in build-fuzz; one test each.
if [ "$QUICK" -eq 0 ]; then
    fuzz_log=$(mktemp "${TMPDIR:-/tmp}/mtl-fuzz.XXXXXX")
    sh tests/fuzz/run_fuzzers.sh "${MTL_FUZZ_SECONDS:-15}" >"$fuzz_log" 2>&1 || true
    cat "$fuzz_log"
    ok=$(grep -c '^fuzz / .* OK' "$fuzz_log" || true)
    bad=$(grep -c '^fuzz / .* FAIL' "$fuzz_log" || true)
    rm -f "$fuzz_log"
    # A build or setup failure prints no target line: count it as one failure.
    [ "$ok" -eq 0 ] && [ "$bad" -eq 0 ] && bad=1
    passed=$((passed + ok))
    failed=$((failed + bad))
fi
# Skips are reported on their own line: the closing line is always the
# "N passed, N failed" that CI reads.
if [ "$skipped" -gt 0 ]; then
    echo "$skipped skipped"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
