#!/bin/sh
# Install the Debian 12 packages mtl needs to build and test, if any is missing.
# clang and libclang-rt-14-dev build the libFuzzer targets tests/run.sh runs.
# Safe to run repeatedly; needs root (or sudo) only when something is missing.
set -eu
PKGS="meson ninja-build pkg-config gcc g++ libopenimageio-dev libopencolorio-dev zlib1g-dev python3 clang libclang-rt-14-dev"
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "mtl: installing$missing" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
