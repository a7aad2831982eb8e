#!/usr/bin/env bash
# Station-scale benchmark (issue 9): time and peak memory of `mepack optimize` on the generated
# station at several scales, side by side with `gltfpack -si 0.5 -cc` on the same glTF input,
# in one run. Prints a Markdown table; with -o FILE also writes it there.
#
#   compare/bench_station.sh [-b build] [-s "0.1 0.3 1 3"] [-t threads] [-o docs/benchmarks-station.md]
#
# Peak memory is GNU time's maximum resident set size. Every number printed was measured here.
set -euo pipefail
cd "$(dirname "$0")/.."

build=build
scales="0.1 0.3 1"
threads=0
out=""
extra_args=()
while getopts "b:s:t:o:a:" opt; do
  case $opt in
    b) build=$OPTARG ;;
    s) scales=$OPTARG ;;
    t) threads=$OPTARG ;;
    o) out=$OPTARG ;;
    a) read -r -a extra_args <<<"$OPTARG" ;;
    *) echo "usage: $0 [-b build] [-s scales] [-t threads] [-o out.md] [-a 'optimize args']" >&2; exit 2 ;;
  esac
done

mepack="$build/mepack"
[ -x "$mepack" ] || { echo "bench_station: $mepack not built" >&2; exit 1; }
command -v /usr/bin/time >/dev/null || { echo "bench_station: needs GNU time (apt-get install time)" >&2; exit 1; }
work=$(mktemp -d /tmp/mepack-station-XXXXXX)
trap 'rm -rf "$work"' EXIT

# Runs a command under GNU time; prints "seconds peak_mib".
measure() {
  /usr/bin/time -f "%e %M" -o "$work/time.txt" "$@" >"$work/cmd.log" 2>&1 || {
    echo "FAILED: $* (see below)" >&2; tail -5 "$work/cmd.log" >&2; echo "failed failed"; return 0; }
  awk '{printf "%.2f %.0f\n", $1, $2 / 1024}' "$work/time.txt"
}

table="| scale | components | input triangles | input MiB | generate s | mepack optimize s | mepack peak MiB | output MiB | gltfpack -si 0.5 -cc s | gltfpack peak MiB | gltfpack MiB |
|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scale in $scales; do
  input="$work/station-$scale.glb"
  read -r gen_s _ < <(measure "$mepack" generate station --scale "$scale" -o "$input")
  "$mepack" inspect --json "$input" >"$work/inspect.json" 2>/dev/null || echo '{}' >"$work/inspect.json"
  components=$(node -e "const r=require('$work/inspect.json'); console.log(r.components ?? '?')")
  triangles=$(node -e "const r=require('$work/inspect.json'); console.log(r.triangles ?? '?')")
  in_mib=$(awk -v b="$(stat -c %s "$input")" 'BEGIN{printf "%.1f", b/1048576}')
  read -r opt_s opt_mib < <(measure "$mepack" optimize -i "$input" -o "$work/out.glb" --threads "$threads" \
    -r "$work/report-$scale.json" "${extra_args[@]}")
  out_mib=$( [ -f "$work/out.glb" ] && awk -v b="$(stat -c %s "$work/out.glb")" 'BEGIN{printf "%.1f", b/1048576}' || echo failed)
  read -r pack_s pack_mib < <(measure gltfpack -i "$input" -o "$work/pack.glb" -si 0.5 -cc)
  pack_out=$( [ -f "$work/pack.glb" ] && awk -v b="$(stat -c %s "$work/pack.glb")" 'BEGIN{printf "%.1f", b/1048576}' || echo failed)
  table+=$'\n'"| $scale | $components | $triangles | $in_mib | $gen_s | $opt_s | $opt_mib | $out_mib | $pack_s | $pack_mib | $pack_out |"
  rm -f "$input" "$work/out.glb" "$work/pack.glb"
done

header="Measured $(date -u +%Y-%m-%d) on $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //');
command: \`compare/bench_station.sh -s \"$scales\" -t $threads${extra_args:+ -a \"${extra_args[*]}\"}\`; mepack $("$mepack" --version 2>/dev/null || echo '(version unknown)'), $(gltfpack -v 2>&1 | head -1 || true)."
printf '%s\n\n%s\n' "$header" "$table"
[ -z "$out" ] || printf '%s\n\n%s\n' "$header" "$table" >"$out"
