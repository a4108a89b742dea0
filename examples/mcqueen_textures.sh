#!/bin/sh
# Make the procedural textures of examples/mcqueen.mtl with `mtl texgen`
# when they are missing: DIR/mcqueen_sticker.png and DIR/mcqueen_dirt.png
# (DIR is build/textures for examples/mcqueen.mtl, which names them
# relative to itself as ../build/textures/...).
#   sh examples/mcqueen_textures.sh MTL DIR
set -eu
MTL=$1
DIR=$2
mkdir -p "$DIR"
for kind in sticker dirt; do
    [ -f "$DIR/mcqueen_$kind.png" ] || "$MTL" texgen "$kind" -o "$DIR/mcqueen_$kind.png" >&2
done
