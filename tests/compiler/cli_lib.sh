# tests/compiler/cli_lib.sh - what the `mtl` command-line tests share, sourced
# by cli_test.sh and cli_bsdf_test.sh: the arguments (MTL_EXECUTABLE
# SOURCE_ROOT, made absolute as $MTL and $ROOT), a scratch folder ($work for
# fixtures and outputs, $logs for the last command's stdout and stderr), the
# case counters and the checks. The caller names the scratch folder in
# $cli_name before sourcing, and prints "$cases cases, $failures failed" last.
if [ $# -ne 2 ]; then
    echo "usage: $0 MTL_EXECUTABLE SOURCE_ROOT" >&2
    exit 2
fi
case $1 in /*) MTL=$1 ;; *) MTL=$(pwd)/$1 ;; esac
case $2 in /*) ROOT=$2 ;; *) ROOT=$(pwd)/$2 ;; esac
# The cases below choose the standard material folder themselves.
unset MTL_STDLIB_DIR

base=$(mktemp -d "${TMPDIR:-/tmp}/mtl-$cli_name.XXXXXX") || exit 1
trap 'rm -rf "$base"' EXIT
trap 'exit 1' HUP INT TERM
work=$base/work   # fixtures and outputs; every command runs here
logs=$base/logs   # stdout and stderr of the last command, saved outputs
mkdir "$work" "$logs"

cases=0
failures=0

fail() {
    failures=$((failures + 1))
    printf 'FAIL: %s\n' "$*"
}

show() { # show LABEL FILE: the first lines of FILE, indented
    sed -n "1,20s/^/    $1: /p" "$2"
}

# run STATUS DESCRIPTION ARG...: run `mtl ARG...` in $work, stdout to
# $logs/out, stderr to $logs/err, and check the exit status.
run() {
    expected=$1
    desc=$2
    shift 2
    cases=$((cases + 1))
    (cd "$work" && exec "$MTL" "$@") >"$logs/out" 2>"$logs/err"
    status=$?
    if [ "$status" -ne "$expected" ]; then
        fail "$desc: exit status $status, expected $expected"
        printf '    command: mtl %s\n' "$*"
        show stdout "$logs/out"
        show stderr "$logs/err"
        return 1
    fi
    return 0
}

# has FILE TEXT DESCRIPTION: FILE contains the fixed string TEXT.
has() {
    cases=$((cases + 1))
    if ! grep -F -e "$2" "$1" >/dev/null 2>&1; then
        fail "$3: '$2' not found in ${1##*/}"
        show "${1##*/}" "$1"
    fi
}

# has_re FILE REGEX DESCRIPTION: FILE matches the extended regular expression.
has_re() {
    cases=$((cases + 1))
    if ! grep -E -e "$2" "$1" >/dev/null 2>&1; then
        fail "$3: /$2/ does not match ${1##*/}"
        show "${1##*/}" "$1"
    fi
}

empty() { # empty FILE DESCRIPTION
    cases=$((cases + 1))
    if [ -s "$1" ]; then
        fail "$2: ${1##*/} is not empty"
        show "${1##*/}" "$1"
    fi
}

same() { # same FILE1 FILE2 DESCRIPTION
    cases=$((cases + 1))
    cmp -s "$1" "$2" || fail "$3: ${1##*/} and ${2##*/} differ"
}

differ() { # differ FILE1 FILE2 DESCRIPTION
    cases=$((cases + 1))
    if cmp -s "$1" "$2"; then fail "$3: ${1##*/} and ${2##*/} are the same"; fi
}

exists() { # exists FILE DESCRIPTION
    cases=$((cases + 1))
    [ -s "$1" ] || fail "$2: ${1##*/} was not written"
}

absent() { # absent FILE DESCRIPTION
    cases=$((cases + 1))
    if [ -e "$1" ]; then fail "$2: ${1##*/} exists"; fi
}

keep() { # keep NAME: save the last stdout as $logs/NAME
    cp "$logs/out" "$logs/$1"
}

