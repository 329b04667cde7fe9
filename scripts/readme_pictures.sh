#!/bin/bash
# Regenerates the README's pictures (docs/img/*.png): the bundled sample cloud through the
# pipeline — the points, their boundary loop, the interpolating mesh, and the mesh smoothed
# within its estimated noise level — each rendered headless by `pointweave render`.
#   scripts/readme_pictures.sh [PW=target/release/pointweave]
set -euo pipefail
cd "$(dirname "$0")/.."
PW=${1:-target/release/pointweave}
[ -x "$PW" ] || cargo build --release -q -p pointweave-cli
IN=testdata/mesh_with_border.xyz
OUT=docs/img
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$OUT"
SIZE=(--size 640x480 --view iso -q)
"$PW" normals "$IN" -o "$TMP/cloud.ply" -q
"$PW" boundary "$IN" -o "$TMP/loops.json" -q
"$PW" mesh "$IN" -o "$TMP/mesh.ply" -q
"$PW" smooth "$TMP/mesh.ply" -o "$TMP/smoothed.ply" -q
"$PW" render "$TMP/cloud.ply" -o "$OUT/sample-cloud.png" "${SIZE[@]}"
"$PW" render "$IN" -o "$OUT/sample-loops.png" --loops "$TMP/loops.json" "${SIZE[@]}"
"$PW" render "$TMP/mesh.ply" -o "$OUT/sample-mesh.png" --wireframe "${SIZE[@]}"
"$PW" render "$TMP/smoothed.ply" -o "$OUT/sample-smoothed.png" --shading smooth "${SIZE[@]}"
ls -l "$OUT"
