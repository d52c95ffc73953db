#!/usr/bin/env bash
# Side by side on the 50 real 7-Scenes frames, one core each, in one run:
# PCL's OrganizedFastMesh + OrganizedEdgeBase (compute only, benches/pcl/pcl_frames.cpp)
# against lacuna's whole pipeline (read, triangulate, detect, characterize, classify,
# report) with --jobs 1 pinned to the same core.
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
mesh=$(awk '{print $2}' "$OUT/pcl.txt" | median)
edges=$(awk '{print $3}' "$OUT/pcl.txt" | median)
both=$(awk '{print $2 + $3}' "$OUT/pcl.txt" | median)
n=$(ls "$FRAMES"/*.depth.png | wc -l)
start=$(date +%s.%N)
taskset -c "$CORE" ./target/release/lacuna detect "$FRAMES"/*.depth.png --fx 585 --fy 585 --cx 320 --cy 240 \
  --jobs 1 --report "$OUT/lacuna.jsonl" 2>/dev/null
end=$(date +%s.%N)
lacuna=$(echo "($end - $start) * 1000 / $n" | bc -l)
printf '| tool (one core, %d 7-Scenes frames) | ms / frame |\n|---|---|\n' "$n"
printf '| PCL OrganizedFastMesh (adaptive cut), median | %.1f |\n' "$mesh"
printf '| PCL OrganizedEdgeBase (NaN boundary, occluding, occluded), median | %.1f |\n' "$edges"
printf '| PCL both, median of the per-frame sums | %.1f |\n' "$both"
printf '| lacuna detect, whole batch from file to report, --jobs 1, mean | %.1f |\n' "$lacuna"
printf '| ratio lacuna / PCL both | %.2f |\n' "$(echo "$lacuna / $both" | bc -l)"
