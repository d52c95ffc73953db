#!/usr/bin/env bash
# The shipped classifier's training set (data/training/) and the sets of its targets
# table (docs/BENCHMARK.md, "Classifier"): synth scenes of both families, real frames
# and scans with the labels of data/labels/ and data/real_labels.tsv.
#
#   bash benches/cls_training_set.sh OUT [REAL_DIR]
#     OUT       work folder (e.g. target/cls): one folder per set, each a `lacuna train`
#               data folder (reports + labels.tsv)
#     REAL_DIR  the real data folder [default: $LACUNA_SHARED/data/real, LACUNA_SHARED
#               defaulting to ../shared from the repository root; a worktree under
#               /work/wt/<name> passes /work/shared/data/real or sets LACUNA_SHARED]
#
# Then data/training/<source>/ is rewritten from the training sets (benches/cls_strip.py:
# the labeled holes and the model's inputs only). Needs the release binary
# (LACUNA overrides it), jq and python3. About 10 minutes on 2 cores.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=$1
REAL=${2:-${LACUNA_SHARED:-$root/../shared}/data/real}
REAL=$(cd "$REAL" && pwd)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
export LACUNA=${LACUNA:-$root/target/release/lacuna}
B="$root/benches/cls_train.sh"
cd "$root"

# synth: two families; train seeds 0-199, validation 5000-5099, held out 10000-10199
bash "$B" data "$OUT" train_bench 0 200
bash "$B" data "$OUT" train_furn 0 200 --scenes furniture
bash "$B" data "$OUT" val_bench 5000 100
bash "$B" data "$OUT" val_furn 5000 100 --scenes furniture
bash "$B" data "$OUT" held_bench 10000 200
bash "$B" data "$OUT" held_furn 10000 200 --scenes furniture
# the changed-settings set of the robustness check: furniture scenes, twice the noise,
# a 0.6x baseline, 320 x 240
W=320 H=240 bash "$B" data "$OUT" held_cross 10000 200 --scenes furniture --noise-scale 2 --baseline-scale 0.6
# the widened simulator (issue #13 item 4): the held-out benchmark scenes with plates
# 1-4 cm thick, their openings with inner walls (evaluation only, not in training)
bash "$B" data "$OUT" held_thick 10000 200 --thickness 0.04

# real: the judged holes of data/real_labels.tsv (evaluation only)
S="$OUT/stanford_judged"
mkdir -p "$S"
(
    cd "$REAL"
    "$LACUNA" detect range_scans/stanford_bunny/chin.ply range_scans/stanford_bunny/top2.ply \
        range_scans/stanford_dragon/dragonStandRight_48.ply range_scans/stanford_happy/happyStandRight_0.ply \
        range_scans/realsense_sofadefrost/capture_cropped.ply \
        --no-timings --no-progress --jobs 2 --report "$S/scans.jsonl" 2>/dev/null
    "$LACUNA" detect meshes/stanford_bunny/bun_zipper.ply --outer none --no-timings --no-progress \
        --report "$S/mesh.json" 2>/dev/null
)
awk -F'\t' 'BEGIN { OFS = "\t"; print "input", "view", "hole", "label" }
    !/^#/ && $1 != "input" && ($5 == "artifact" || $5 == "opening") { print $1, $2, $3, $5 }' \
    "$root/data/real_labels.tsv" > "$S/labels.tsv"

# real: the 7-Scenes frames, split by frame (train 150-174, held out 175-199, never mixed),
# with the cross-view labels of issue #11 (data/labels/, inputs relative to REAL)
LABELS=${LABELS:-$root/data/labels}
F=multiview/7scenes_tsdf_fusion/frames
K=multiview/7scenes_tsdf_fusion/camera-intrinsics.txt
mkdir -p "$OUT/7s_train" "$OUT/7s_held"
(
    cd "$REAL"
    "$LACUNA" detect $F/frame-0001[5-6]?.depth.png $F/frame-00017[0-4].depth.png --sensor 7scenes \
        --intrinsics $K --no-timings --no-progress --jobs 2 --report "$OUT/7s_train/frames.jsonl" 2>/dev/null
    "$LACUNA" detect $F/frame-00017[5-9].depth.png $F/frame-0001[8-9]?.depth.png --sensor 7scenes \
        --intrinsics $K --no-timings --no-progress --jobs 2 --report "$OUT/7s_held/frames.jsonl" 2>/dev/null
)
cp "$LABELS/7scenes-train.tsv" "$OUT/7s_train/labels.tsv"
cp "$LABELS/7scenes-test.tsv" "$OUT/7s_held/labels.tsv"

# the shipped training set: the labeled holes and the model's inputs
FEATURES=torsion_entropy_64,tangent_entropy_64,nearer_share,farther_share,median_range_diff,island_range_diff,angular_perimeter,angular_area,compactness,convexity,roughness_1,roughness_4,roughness_16,turning_3d,planarity,depth_spread,continuity,step_share,far_rim,shadow_side,shadow_fit,shadow_width,incidence
rm -rf "$root/data/training"
python3 "$root/benches/cls_strip.py" "$OUT/train_bench/reports" "$root/data/training/synth-benchmark" "$FEATURES"
python3 "$root/benches/cls_strip.py" "$OUT/train_furn/reports" "$root/data/training/synth-furniture" "$FEATURES"
python3 "$root/benches/cls_strip.py" "$OUT/7s_train" "$root/data/training/7scenes-train" "$FEATURES"
