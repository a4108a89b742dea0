#!/bin/sh
# Make the procedural textures of examples/mcqueen.mtl with `mtl texgen`
# (and `mtl b2r`) when they are missing, in DIR (build/textures for
# examples/mcqueen.mtl, which names them relative to itself as
# ../build/textures/...):
#   mcqueen_sticker.png     the sticker's mask
#   mcqueen_dirt.png        the dirt's mask
#   mcqueen_flakes_b2r.tx   the slope moments of the metallic flakes' normal map
#                           (mcqueen_flakes.exr), for the base's specular
#   sh examples/mcqueen_textures.sh MTL DIR
set -eu
MTL=$1
DIR=$2
mkdir -p "$DIR"
for kind in sticker dirt; do
    [ -f "$DIR/mcqueen_$kind.png" ] || "$MTL" texgen "$kind" -o "$DIR/mcqueen_$kind.png" >&2
done
for kind in flakes; do
    [ -f "$DIR/mcqueen_$kind.exr" ] || "$MTL" texgen "$kind" -o "$DIR/mcqueen_$kind.exr" >&2
    [ -f "$DIR/mcqueen_${kind}_b2r.tx" ] ||
        "$MTL" b2r "$DIR/mcqueen_$kind.exr" -o "$DIR/mcqueen_${kind}_b2r.tx" >&2
done
