#!/bin/sh
# The cost of cross-view evidence (issue #11 item 3, docs/BENCHMARK.md "Cost"): the first N
# of the 50 real 7-Scenes frames (150-199), detected single-view and with `--poses`
# (neighbours `auto`: every other view up to 12 views, else +-10, 20, 40 frames), `--jobs 1`,
# REPEATS runs each; prints per N the median CPU time (user + sys, /usr/bin/time) of both,
# their ratio, and the median peak RSS of both. Target: at most 3x the CPU at 50 frames,
# peak RSS flat in the number of views (views are streamed, neighbours read when needed).
# usage: benches/evidence_cost.sh [REPEATS] [N...]   (release build; needs /work/shared;
#        run with nice on a shared machine)
set -eu
REPO=$(cd "$(dirname "$0")/.." && pwd)
L=${LACUNA:-$REPO/target/release/lacuna}
REAL=${LACUNA_REAL:-/work/shared/data/real}
reps=${1:-3}
[ $# -gt 0 ] && shift
sizes=${*:-10 20 30 40 50}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$REAL"
D=multiview/7scenes_tsdf_fusion
all=$(ls $D/frames/frame-0001[5-9]?.depth.png)
K="--sensor 7scenes --intrinsics $D/camera-intrinsics.txt --jobs 1 --no-timings"
run() { # OUT ARGS...: appends "cpu_seconds peak_rss_kb" to OUT
  out=$1; shift
  /usr/bin/time -f '%U %S %M' -o "$tmp/t" "$L" detect "$@" --report "$tmp/r.jsonl" >/dev/null 2>&1
  awk '{ printf "%.2f %d\n", $1 + $2, $3 }' "$tmp/t" >> "$out"
}
med() { # FILE COLUMN: the median of a column
  cut -d' ' -f"$2" "$1" | sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}
echo "| frames | CPU single-view (s) | CPU with --poses (s) | ratio | peak RSS single-view (MB) | peak RSS with --poses (MB) |"
echo "| --- | --- | --- | --- | --- | --- |"
for n in $sizes; do
  f=$(echo "$all" | head -n "$n")
  rm -f "$tmp/plain" "$tmp/poses"
  i=0
  while [ "$i" -lt "$reps" ]; do
    # shellcheck disable=SC2086
    run "$tmp/plain" $f $K
    # shellcheck disable=SC2086
    run "$tmp/poses" $f $K --poses $D/frames
    i=$((i + 1))
  done
  cp=$(med "$tmp/plain" 1); cq=$(med "$tmp/poses" 1)
  rp=$(med "$tmp/plain" 2); rq=$(med "$tmp/poses" 2)
  awk -v n="$n" -v cp="$cp" -v cq="$cq" -v rp="$rp" -v rq="$rq" 'BEGIN {
    printf "| %d | %.2f | %.2f | %.2fx | %.0f | %.0f |\n", n, cp, cq, cq / cp, rp / 1024, rq / 1024 }'
done
