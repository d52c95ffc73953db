#!/usr/bin/env bash
# The labeled benchmark of docs/BENCHMARK.md: synth training and held-out scenes,
# run `lacuna detect` with each parameter setting on both the EXR and the
# scattered-PLY versions, and evaluate with `lacuna eval`.
#
#   bash benches/synth_grid.sh grid    [OUT]   # one-factor-at-a-time grid on training seeds
#   bash benches/synth_grid.sh heldout [OUT] "NAME:FLAGS" ...
#                                                # train-calibrated thresholds applied to held-out seeds
#
# OUT defaults to target/bench. Needs `cargo build --release` first.
# Each line printed: name, format, recall artifact/opening, spurious, scored
# holes (artifact/opening), score AUC, score balanced accuracy (threshold in
# force), best balanced accuracy, size-rule AUC (artifact if larger), its best
# balanced accuracy, Spearman(tangent entropy, contour length).
set -euo pipefail
MODE=${1:-grid}
OUT=${2:-target/bench}
shift $(( $# >= 2 ? 2 : $# ))
BIN=${LACUNA:-target/release/lacuna}
TRAIN_SEED=0
HELD_SEED=10000
COUNT=${COUNT:-120}
W=256
H=192

mkdir -p "$OUT"
[ -d "$OUT/train" ] || "$BIN" synth --out "$OUT/train" --seed $TRAIN_SEED --count "$COUNT" --width $W --height $H 2>/dev/null
[ -d "$OUT/held" ] || "$BIN" synth --out "$OUT/held" --seed $HELD_SEED --count "$COUNT" --width $W --height $H 2>/dev/null

# run NAME SET FLAGS... : detect both formats of SET, eval, print summary lines
run() {
  local name=$1 set=$2
  shift 2
  local dir="$OUT/runs/$set/$name"
  mkdir -p "$dir"
  for fmt in exr ply; do
    "$BIN" detect --no-timings --jobs 2 "$@" "$OUT/$set"/scene-*."$fmt" --report "$dir/$fmt.jsonl" 2>/dev/null || true
  done
  local train_args=()
  if [ "$set" = held ]; then
    train_args=(--train "$OUT/runs/train/$name/eval.json")
  fi
  "$BIN" eval --data "$OUT/$set" --reports "$dir" --json "$dir/eval.json" \
    --labels-out "$dir/labels.tsv" "${train_args[@]}" > "$dir/table.txt"
  awk -v name="$name" -v set="$set" '
    /^== /        { fmt=$2; sub(":", "", fmt); spur=$7; sub("\\(", "", spur) }
    /^regions:/   { ra=$(NF-2); sub(",", "", ra); ro=$NF }
    /^scored/     { sa=$3; so=$5 }
    /^score > t/  { sauc=$4; sba=$(NF-1); sbest=$NF }
    /^size: artifact if larger/ { zauc=$5; zba=$(NF-1); zbest=$NF }
    /^Spearman/   { tang=$(NF-2); sub(",", "", tang);
                    printf "%-28s %-5s %-3s recall %s/%s spurious %-4s scored %s/%s | score AUC %s bal %s best %s | size AUC %s bal %s best %s | rho(S_T,len) %s\n",
                      name, set, fmt, ra, ro, spur, sa, so, sauc, sba, sbest, zauc, zba, zbest, tang }
  ' "$dir/table.txt"
}

if [ "$MODE" = grid ]; then
  run default train
  for a in 2.5 4 5; do run "alpha=$a" train --alpha $a; done
  for j in 0.02 0.05 0.08; do run "depth_jump=$j" train --depth-jump $j; done
  for q in 3 6; do run "q=$q" train --q $q; done
  for m in 0 1; do run "m=$m" train --history $m; done
  for r in 0.25 0.5; do run "r=$r" train --bin-width $r; done
  for e in apen sampen; do run "estimator=$e" train --estimator $e --bin-width 0.2; done
  for s in median_mad rank; do run "standardize=$s" train --standardize $s; done
  for b in 1e-4 1e-2; do run "beta=$b" train --beta $b; done
  for c in 4 16; do run "context=$c" train --context-radius $c; done
else
  for spec in "$@"; do
    name=${spec%%:*}
    flags=${spec#*:}
    # shellcheck disable=SC2086
    [ -f "$OUT/runs/train/$name/eval.json" ] || run "$name" train $flags
    # shellcheck disable=SC2086
    run "$name" held $flags
  done
fi
