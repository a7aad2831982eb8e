#!/bin/sh
# Instancing beside the peers on the same glTF input (docs/similarity.md):
#   mepack optimize --no-simplify          (weld + similarity mapping; no simplification)
#   gltfpack -i in.glb -o out.glb          (its default: dedup, merge, quantize), and -noq -ke
#   gltf-transform dedup, then instance    (exact dedup, then EXT_mesh_gpu_instancing)
# For each output: unique meshes, stored and drawn triangles (build/bench_instance count), file
# bytes, wall time and peak memory (GNU time).
# Usage: compare/bench_instance_peers.sh [build-dir] in.glb...
set -eu
build=${1:-build}
shift
root=$(cd "$(dirname "$0")/.." && pwd)
gt="$root/node_modules/.bin/gltf-transform"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
measure() {  # label output command...
  label=$1; file=$2; shift 2
  /usr/bin/time -f "%e %M" -o "$out/time" "$@" >/dev/null 2>"$out/err" || { echo "| $label | failed: $(tail -1 "$out/err") |"; return; }
  set -- $(cat "$out/time")
  row=$("$build/bench_instance" count "$file" | tail -1 | cut -d'|' -f3-6)
  printf '| %s |%s| %s | %s | %s |\n' "$label" "$row" "$(stat -c %s "$file")" "$1" "$(( $2 / 1024 ))"
}
for in in "$@"; do
  name=$(basename "$in" .glb)
  echo "### $name ($(stat -c %s "$in") bytes)"
  echo
  echo '| tool | nodes | unique meshes | stored triangles | drawn triangles (as read back) | file bytes | seconds | peak MB |'
  echo '|---|---:|---:|---:|---:|---:|---:|---:|'
  measure "input" "$in" true
  measure "mepack optimize --no-simplify" "$out/$name.mepack.glb" "$build/mepack" optimize -i "$in" -o "$out/$name.mepack.glb" --no-simplify
  measure "mepack optimize --no-simplify --instance-mode paper" "$out/$name.paper.glb" "$build/mepack" optimize -i "$in" -o "$out/$name.paper.glb" --no-simplify --instance-mode paper
  measure "gltfpack -i in.glb -o out.glb" "$out/$name.gltfpack.glb" gltfpack -i "$in" -o "$out/$name.gltfpack.glb"
  measure "gltfpack -noq -ke (no quantization, keep extras)" "$out/$name.gltfpack-noq.glb" gltfpack -noq -ke -i "$in" -o "$out/$name.gltfpack-noq.glb"
  measure "gltf-transform dedup" "$out/$name.dedup.glb" "$gt" dedup "$in" "$out/$name.dedup.glb"
  measure "gltf-transform dedup + instance" "$out/$name.gt.glb" "$gt" instance "$out/$name.dedup.glb" "$out/$name.gt.glb"
  echo
done
echo "command: compare/bench_instance_peers.sh $build $*"
