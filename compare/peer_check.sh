#!/usr/bin/env bash
# Quick goal check per real model: mepack optimize (default) vs gltf-transform optimize --compress draco
# on the plain conversion, both gzip -9. Usage: compare/peer_check.sh build/mepack out_dir
set -euo pipefail
mepack=$1; out=$2; mkdir -p "$out"
root=$(cd "$(dirname "$0")/.." && pwd)
models=${MEPACK_MODELS:-$root/../shared/models}
printf "%-45s %10s %10s %10s %8s\n" model plain_gz mepack_gz peer_gz ratio
for f in "$models"/*/*.ifc "$models"/gltf-2cylinderengine/2CylinderEngine.gltf; do
  name=$(basename "${f%.*}")
  "$mepack" convert -i "$f" -o "$out/$name.glb" >/dev/null 2>&1 || { echo "$name: convert failed"; continue; }
  "$mepack" optimize -i "$f" -o "$out/$name.mepack.glb" -r "$out/$name.report.json" >/dev/null 2>&1 || { echo "$name: optimize failed"; continue; }
  [ -f "$out/$name.peer.glb" ] || "$root/node_modules/.bin/gltf-transform" optimize "$out/$name.glb" "$out/$name.peer.glb" --compress draco >/dev/null 2>&1 || true
  p=$(gzip -9 -c "$out/$name.glb" | wc -c); m=$(gzip -9 -c "$out/$name.mepack.glb" | wc -c); g=$(gzip -9 -c "$out/$name.peer.glb" | wc -c)
  printf "%-45s %10d %10d %10d %8.3f\n" "$name" "$p" "$m" "$g" "$(echo "$m / $g" | bc -l)"
done
