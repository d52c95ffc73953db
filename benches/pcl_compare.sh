#!/usr/bin/env bash
# Side by side on the 50 real 7-Scenes frames, one core each, in one run:
# PCL's OrganizedFastMesh + OrganizedEdgeBase (compute only, benches/pcl/pcl_frames.cpp)
# against lacuna's whole pipeline (read, triangulate, detect, characterize, classify,
# report; --sensor 7scenes) with --jobs 1 pinned to the same core. CPU times (thread
# CPU for PCL, user + sys of the process for lacuna) next to wall times: on a shared
# machine the CPU ratio is the one to read.
#
#   bash benches/pcl_compare.sh            # needs Debian's libpcl-dev; skips otherwise
#
# Frames: $LACUNA_SHARED/data/real/multiview/7scenes_tsdf_fusion/frames (default
# LACUNA_SHARED=../shared), read by both as the 16-bit PNG depth images they are.
set -euo pipefail
cd "$(dirname "$0")/.."
SHARED=${LACUNA_SHARED:-../shared}
FRAMES="$SHARED/data/real/multiview/7scenes_tsdf_fusion/frames"
OUT=${OUT:-target/pcl}
CORE=${CORE:-0}
if ! pkg-config --exists pcl_surface-1.13 2>/dev/null && ! ls /usr/include/pcl-*/pcl/surface/organized_fast_mesh.h >/dev/null 2>&1; then
  echo "libpcl-dev is not installed (apt install libpcl-dev): skipping the PCL side-by-side" >&2
  exit 0
fi
mkdir -p "$OUT"
PCL_INC=$(ls -d /usr/include/pcl-* | head -1)
if [ ! -x "$OUT/pcl_frames" ] || [ benches/pcl/pcl_frames.cpp -nt "$OUT/pcl_frames" ]; then
  g++ -O2 -std=c++17 -I"$PCL_INC" -I/usr/include/eigen3 \
    benches/pcl/pcl_frames.cpp -o "$OUT/pcl_frames" \
    -lpcl_surface -lpcl_features -lpcl_search -lpcl_kdtree -lpcl_common -lpng16
fi
cargo build --release -q
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
taskset -c "$CORE" "$OUT/pcl_frames" 585 585 320 240 "$FRAMES"/*.depth.png > "$OUT/pcl.txt"
# Columns 2, 3: thread CPU ms; 6, 7: wall ms.
mesh=$(awk '{print $2}' "$OUT/pcl.txt" | median)
edges=$(awk '{print $3}' "$OUT/pcl.txt" | median)
both=$(awk '{print $2 + $3}' "$OUT/pcl.txt" | median)
both_wall=$(awk '{print $6 + $7}' "$OUT/pcl.txt" | median)
n=$(ls "$FRAMES"/*.depth.png | wc -l)
# lacuna: CPU (user + sys) of the whole process, every thread pinned to the same core,
# and wall time; the report's per-view stage CPU times (read, triangulate, detect,
# characterize) summed, median over the frames.
start=$(date +%s.%N)
/usr/bin/time -f "%U %S" -o "$OUT/lacuna.time" taskset -c "$CORE" ./target/release/lacuna detect \
  "$FRAMES"/*.depth.png --sensor 7scenes --fx 585 --fy 585 --cx 320 --cy 240 \
  --jobs 1 --report "$OUT/lacuna.jsonl" 2>/dev/null
end=$(date +%s.%N)
lacuna_wall=$(echo "($end - $start) * 1000 / $n" | bc -l)
lacuna_cpu=$(awk -v n="$n" '{print ($1 + $2) * 1000 / n}' "$OUT/lacuna.time")
stages=$(python3 - "$OUT/lacuna.jsonl" <<'PY'
import json, statistics, sys
text, sums, i = open(sys.argv[1]).read(), [], 0
dec = json.JSONDecoder()
while i < len(text):
    if text[i].isspace():
        i += 1
        continue
    report, i = dec.raw_decode(text, i)
    sums += [sum(v["timings"].values()) * 1e3 for v in report["views"]]
print(statistics.median(sums))
PY
)
printf '| tool (one core, %d 7-Scenes frames) | CPU ms / frame | wall ms / frame |\n|---|---|---|\n' "$n"
printf '| PCL OrganizedFastMesh (adaptive cut), median | %.1f | |\n' "$mesh"
printf '| PCL OrganizedEdgeBase (NaN boundary, occluding, occluded), median | %.1f | |\n' "$edges"
printf '| PCL both, median of the per-frame sums | %.1f | %.1f |\n' "$both" "$both_wall"
printf '| lacuna detect --jobs 1, whole process from file to report, mean | %.1f | %.1f |\n' "$lacuna_cpu" "$lacuna_wall"
printf '| lacuna, median of the per-frame stage CPU sums (read to classes) | %.1f | |\n' "$stages"
printf '| ratio lacuna / PCL both (whole-process CPU) | %.2f | %.2f |\n' \
  "$(echo "$lacuna_cpu / $both" | bc -l)" "$(echo "$lacuna_wall / $both_wall" | bc -l)"
