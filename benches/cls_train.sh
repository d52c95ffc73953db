#!/usr/bin/env bash
# The shipped classifier's data (docs/BENCHMARK.md, "Classifier"): synth scenes,
# `lacuna detect --report` on the EXR and scattered-PLY version of each, and
# `lacuna eval --labels-out` for the labels TSV that `lacuna train` reads.
#
#   bash benches/cls_train.sh data OUT NAME SEED COUNT [SYNTH FLAGS...]
#       (W, H: image size, default 256 x 192)
#       -> OUT/NAME/scenes (synth), OUT/NAME/reports/{exr,ply}.jsonl + labels.tsv,
#          OUT/NAME/table.txt (eval, default model profile), OUT/NAME/eval.json
#   bash benches/cls_train.sh paper OUT NAME [TRAIN_NAME]
#       -> the paper profile on the same scenes: OUT/NAME/paper/..., thresholds
#          from OUT/TRAIN_NAME/paper/eval.json when given
#
# Needs `cargo build --release` first (LACUNA overrides the binary) and jq. The EXR
# of each scene is detected with `--baseline` set to its projector (labels JSON).
set -euo pipefail
BIN=${LACUNA:-target/release/lacuna}
MODE=$1 OUT=$2 NAME=$3
shift 3
D="$OUT/$NAME"
if [ "$MODE" = data ]; then
  SEED=$1 COUNT=$2
  shift 2
  mkdir -p "$D/reports"
  "$BIN" synth --out "$D/scenes" --seed "$SEED" --count "$COUNT" --width "${W:-256}" --height "${H:-192}" "$@" 2>/dev/null
  # the depth maps one by one, each with its projector as the emitter baseline
  # (the shadow cues); the scattered points in one batch (no grid: no shadow cues)
  mkdir -p "$D/reports/exr.d"
  for s in "$D/scenes"/scene-*.exr; do
    n=$(basename "$s" .exr)
    echo "$s $(jq -r '.projector | map(tostring) | join(",")' "$D/scenes/$n.labels.json") $D/reports/exr.d/$n.json"
  done | xargs -P 2 -n 3 sh -c '"$0" detect --no-timings --jobs 1 "$1" --baseline="$2" --report "$3" 2>/dev/null || true' "$BIN"
  cat "$D/reports/exr.d"/*.json > "$D/reports/exr.jsonl"
  rm -r "$D/reports/exr.d"
  "$BIN" detect --no-timings --jobs 2 "$D/scenes"/scene-*.ply --report "$D/reports/ply.jsonl" 2>/dev/null || true
  "$BIN" eval --data "$D/scenes" --reports "$D/reports" --json "$D/eval.json" \
    --labels-out "$D/reports/labels.tsv" > "$D/table.txt"
else
  TRAIN=${1:-}
  P="$D/paper"
  mkdir -p "$P/reports"
  for fmt in exr ply; do
    "$BIN" detect --no-timings --jobs 2 --profile paper "$D/scenes"/scene-*."$fmt" --report "$P/reports/$fmt.jsonl" 2>/dev/null || true
  done
  args=()
  [ -n "$TRAIN" ] && args=(--train "$OUT/$TRAIN/paper/eval.json")
  "$BIN" eval --data "$D/scenes" --reports "$P/reports" --json "$P/eval.json" "${args[@]}" > "$P/table.txt"
fi
