#!/usr/bin/env bash
# Quick goal check per real model: mepack optimize (default) vs gltf-transform optimize --compress draco
# on the plain conversion, both gzip -9. Usage: compare/peer_check.sh build/mepack out_dir
# Peer files already in out_dir (<model>.peer.glb) are reused. json_gz is the gzip -9 size of the
# JSON chunk of mepack's GLB alone (the document overhead). The last line is the median ratio.
set -euo pipefail
mepack=$1; out=$2; mkdir -p "$out"
root=$(cd "$(dirname "$0")/.." && pwd)
models=${MEPACK_MODELS:-$root/../shared/models}
printf "%-45s %10s %10s %10s %10s %8s\n" model plain_gz mepack_gz json_gz peer_gz ratio
ratios=()
for f in "$models"/*/*.ifc "$models"/gltf-2cylinderengine/2CylinderEngine.gltf; do
  name=$(basename "${f%.*}")
  "$mepack" convert -i "$f" -o "$out/$name.glb" >/dev/null 2>&1 || { echo "$name: convert failed"; continue; }
  "$mepack" optimize -i "$f" -o "$out/$name.mepack.glb" -r "$out/$name.report.json" >/dev/null 2>&1 || { echo "$name: optimize failed"; continue; }
  [ -f "$out/$name.peer.glb" ] || "$root/node_modules/.bin/gltf-transform" optimize "$out/$name.glb" "$out/$name.peer.glb" --compress draco >/dev/null 2>&1 || true
  p=$(gzip -9 -c "$out/$name.glb" | wc -c); m=$(gzip -9 -c "$out/$name.mepack.glb" | wc -c); g=$(gzip -9 -c "$out/$name.peer.glb" | wc -c)
  json_length=$(od -An -tu4 -j12 -N4 "$out/$name.mepack.glb" | tr -d ' ')
  j=$(head -c "$((20 + json_length))" "$out/$name.mepack.glb" | tail -c "$json_length" | gzip -9 | wc -c)
  ratio=$(echo "$m / $g" | bc -l)
  ratios+=("$ratio")
  printf "%-45s %10d %10d %10d %10d %8.3f\n" "$name" "$p" "$m" "$j" "$g" "$ratio"
done
if [ ${#ratios[@]} -gt 0 ]; then
  median=$(printf "%s\n" "${ratios[@]}" | sort -g | awk '{v[NR]=$1} END {if (NR % 2) print v[(NR+1)/2]; else print (v[NR/2]+v[NR/2+1])/2}')
  printf "median ratio over %d models: %.3f\n" "${#ratios[@]}" "$median"
fi
