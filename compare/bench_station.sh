#!/usr/bin/env bash
# Station-scale benchmark (issue 9): time and peak memory of `mepack optimize` on the generated
# station at several scales, side by side with `gltfpack -si 0.5 -cc` on the same glTF input,
# in one run. Prints a Markdown table; with -o FILE also writes it there.
#
#   compare/bench_station.sh [-b build] [-s "0.1 0.3 1 3"] [-t threads] [-f glb|ifc] [-o out.md] [-k reports-dir] [-a 'optimize args']
#
# -k keeps each scale's `mepack optimize` report (stage wall and CPU seconds) in reports-dir.
# -f ifc generates the station as IFC4 and optimizes that (the chunked IFC import,
# docs/ifc-import.md); gltfpack cannot read IFC, so its columns are then "-".
#
# Peak memory is GNU time's maximum resident set size. Every number printed was measured here.
set -euo pipefail
cd "$(dirname "$0")/.."

build=build
scales="0.1 0.3 1"
threads=0
out=""
keep=""
extra_args=()
format=glb
while getopts "b:s:t:o:a:k:f:" opt; do
  case $opt in
    b) build=$OPTARG ;;
    s) scales=$OPTARG ;;
    t) threads=$OPTARG ;;
    o) out=$OPTARG ;;
    a) read -r -a extra_args <<<"$OPTARG" ;;
    k) keep=$OPTARG; mkdir -p "$keep" ;;
    f) format=$OPTARG ;;
    *) echo "usage: $0 [-b build] [-s scales] [-t threads] [-f glb|ifc] [-o out.md] [-k reports-dir] [-a 'optimize args']" >&2; exit 2 ;;
  esac
done

mepack="$build/mepack"
[ -x "$mepack" ] || { echo "bench_station: $mepack not built" >&2; exit 1; }
command -v /usr/bin/time >/dev/null || { echo "bench_station: needs GNU time (apt-get install time)" >&2; exit 1; }
work=$(mktemp -d /tmp/mepack-station-XXXXXX)
trap 'rm -rf "$work"' EXIT

# Runs a command under GNU time; prints "wall_seconds cpu_seconds peak_mib" (cpu = user + system).
measure() {
  /usr/bin/time -f "%e %U %S %M" -o "$work/time.txt" "$@" >"$work/cmd.log" 2>&1 || {
    echo "FAILED: $* (see below)" >&2; tail -5 "$work/cmd.log" >&2; echo "failed failed failed"; return 0; }
  awk '{printf "%.1f %.1f %.0f\n", $1, $2 + $3, $4 / 1024}' "$work/time.txt"
}
load() { cut -d' ' -f1 /proc/loadavg; }

# On a shared machine wall time mostly measures the other jobs: every row also gives CPU time
# (user + system) and the 1-minute load average before the mepack run.
table="| scale | components | input triangles | input MiB | load | mepack wall s | mepack CPU s | mepack peak MiB | output MiB | gltfpack wall s | gltfpack CPU s | gltfpack peak MiB | gltfpack MiB | wall ratio | CPU ratio |
|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scale in $scales; do
  input="$work/station-$scale.$format"
  read -r _ _ _ < <(measure "$mepack" generate station --scale "$scale" -o "$input")
  "$mepack" inspect --json -i "$input" >"$work/inspect.json" 2>/dev/null || echo '{}' >"$work/inspect.json"
  components=$(node -e "const r=require('$work/inspect.json'); console.log(r.components ?? '?')")
  triangles=$(node -e "const r=require('$work/inspect.json'); console.log(r.triangles ?? '?')")
  in_mib=$(awk -v b="$(stat -c %s "$input")" 'BEGIN{printf "%.1f", b/1048576}')
  load_before=$(load)
  read -r opt_s opt_cpu opt_mib < <(measure "$mepack" optimize -i "$input" -o "$work/out.glb" --threads "$threads" \
    -r "$work/report-$scale.json" "${extra_args[@]}")
  [ -z "$keep" ] || cp "$work/report-$scale.json" "$keep/station-$scale.report.json" 2>/dev/null || true
  out_mib=$( [ -f "$work/out.glb" ] && awk -v b="$(stat -c %s "$work/out.glb")" 'BEGIN{printf "%.1f", b/1048576}' || echo failed)
  if [ "$format" = glb ]; then
    read -r pack_s pack_cpu pack_mib < <(measure gltfpack -i "$input" -o "$work/pack.glb" -si 0.5 -cc)
    pack_out=$( [ -f "$work/pack.glb" ] && awk -v b="$(stat -c %s "$work/pack.glb")" 'BEGIN{printf "%.1f", b/1048576}' || echo failed)
  else
    pack_s=- pack_cpu=- pack_mib=- pack_out=-
  fi
  wall_ratio=$(awk -v a="$opt_s" -v b="$pack_s" 'BEGIN{ if (b > 0) printf "%.2f", a / b; else print "?" }')
  cpu_ratio=$(awk -v a="$opt_cpu" -v b="$pack_cpu" 'BEGIN{ if (b > 0) printf "%.2f", a / b; else print "?" }')
  table+=$'\n'"| $scale | $components | $triangles | $in_mib | $load_before | $opt_s | $opt_cpu | $opt_mib | $out_mib | $pack_s | $pack_cpu | $pack_mib | $pack_out | $wall_ratio | $cpu_ratio |"
  rm -f "$input" "$work/out.glb" "$work/pack.glb"
done

header="Measured $(date -u +%Y-%m-%dT%H:%MZ) on $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //');
command: \`compare/bench_station.sh -s \"$scales\" -t $threads -f $format${extra_args:+ -a \"${extra_args[*]}\"}\`; mepack $("$mepack" --version 2>/dev/null || echo '(version unknown)'), $(gltfpack -v 2>&1 | head -1 || true)."
printf '%s\n\n%s\n' "$header" "$table"
[ -z "$out" ] || printf '%s\n\n%s\n' "$header" "$table" >"$out"
