#!/bin/sh
# The honest measure (issue #11 item 6, docs/BENCHMARK.md "Real labels from cross-view
# evidence"): the single-view classifier (default profile and --profile paper) and the
# size-only rule scored by `lacuna eval --labels` against the real cross-view evidence
# labels of data/labels/, per source. Reports are made WITHOUT --poses (the model's own
# calls). Two thresholds per rule: the shipped one (the score) or in-sample (size), and
# the one calibrated on the training labels (`--train`, 7-Scenes frames 150-174; the
# held-out frames 175-199 are never tuned on).
# usage: benches/evidence_measure.sh OUTDIR   (release build; needs /work/shared)
set -eu
REPO=$(cd "$(dirname "$0")/.." && pwd)
L=${LACUNA:-$REPO/target/release/lacuna}
REAL=${LACUNA_REAL:-/work/shared/data/real}
OUT=$(mkdir -p "$1" && cd "$1" && pwd)
LAB=$REPO/data/labels
cd "$REAL"
F=$(ls multiview/7scenes_tsdf_fusion/frames/frame-0001[5-9]?.depth.png)
K="--sensor 7scenes --intrinsics multiview/7scenes_tsdf_fusion/camera-intrinsics.txt"
for p in model paper; do
  # shellcheck disable=SC2086
  "$L" detect $F $K --profile "$p" --no-timings --report "$OUT/7s-$p.jsonl" 2>/dev/null
  "$L" detect range_scans/stanford_bunny/*.ply --profile "$p" --no-timings --report "$OUT/bunny-$p.jsonl" 2>/dev/null
  "$L" eval --labels "$LAB/7scenes-train.tsv" --reports "$OUT/7s-$p.jsonl" --json "$OUT/train-$p.json" > "$OUT/train-$p.txt"
  "$L" eval --labels "$LAB/7scenes-test.tsv" --reports "$OUT/7s-$p.jsonl" --json "$OUT/test-$p.json" > "$OUT/test-$p.txt"
  "$L" eval --labels "$LAB/7scenes-test.tsv" --reports "$OUT/7s-$p.jsonl" --train "$OUT/train-$p.json" --json "$OUT/test-$p-train.json" > "$OUT/test-$p-train.txt"
  "$L" eval --labels "$LAB/bunny.tsv" --reports "$OUT/bunny-$p.jsonl" --json "$OUT/bunny-$p.json" > "$OUT/bunny-$p.txt"
done
# The table: numbers as eval wrote them in its JSON.
python3 - "$OUT" <<'PY'
import json, sys
o = sys.argv[1]
def f(x): return '-' if x is None else f'{x:.3f}'
def row(name, key):
    m = json.load(open(f'{o}/{key}-model.json'))['formats'][0]
    p = json.load(open(f'{o}/{key}-paper.json'))['formats'][0]
    t = None
    if key == 'test':
        t = json.load(open(f'{o}/test-model-train.json'))['formats'][0]
    sc, ms, ps = m['scored'], m['score'], p['score']
    # the size rule's direction: the better one on the training labels
    tr = json.load(open(f'{o}/train-model.json'))['formats'][0]
    big = (tr['size_larger'] or {}).get('balanced_accuracy', -1) >= (tr['size_smaller'] or {}).get('balanced_accuracy', -1)
    size = (m['size_larger'] if big else m['size_smaller']) or {'auc': None, 'balanced_accuracy': None}
    tsize = None
    if t:
        tsize = t['size_larger'] if big else t['size_smaller']
    print(f"| {name} | {sc['artifact']:.0f} | {sc['opening']:.0f} | {f(ms['auc'])} | {f(ms['balanced_accuracy'])} | "
          f"{f(t['score']['balanced_accuracy']) if t else '-'} | {f(ps['auc'])} | {f(ps['balanced_accuracy'])} | "
          f"{'larger' if big else 'smaller'} {f(size['auc'])} | {f(size['balanced_accuracy'])} | "
          f"{f(tsize['balanced_accuracy']) if tsize else '-'} |")
print('| source | artifacts | openings | model AUC | model bal. acc. (shipped threshold) | model bal. acc. (threshold from train) | paper AUC | paper bal. acc. | size-only: artifact if, AUC | size-only bal. acc. (in-sample) | size-only bal. acc. (threshold from train) |')
print('| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |')
row('7-Scenes train 150-174', 'train')
row('7-Scenes test 175-199 (held out)', 'test')
row('bunny (10 scans; one class only: not scorable)', 'bunny')
PY
