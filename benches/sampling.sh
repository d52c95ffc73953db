#!/usr/bin/env bash
# The sampling benchmark (docs/BENCHMARK.md, "Sampling"): the same labelled scenes
# (`lacuna synth --scenes planes`: a tilted wall with openings and dark patches, no
# shadows) sampled by every pattern of `--sampling`, detected with the shipped
# rule and with a "before" setting, scored by `lacuna eval`.
#
#   bash benches/sampling.sh OUT [SEED COUNT [SETTING...]]
#       SETTING = NAME:FLAGS (default: "now:" and "before:--k 3", the rule of
#       scattered PLY points before issue 17)
#       -> OUT/PATTERN/scenes, OUT/PATTERN/NAME/{ply.jsonl,eval.json,table.txt},
#          OUT/table.md (recall, false holes, false holes per million points)
#
# Needs `cargo build --release` first (LACUNA overrides the binary).
set -euo pipefail
BIN=${LACUNA:-target/release/lacuna}
OUT=$1
SEED=${2:-20000}
COUNT=${3:-40}
shift $(( $# < 3 ? $# : 3 ))
SETTINGS=("$@")
[ ${#SETTINGS[@]} -eq 0 ] && SETTINGS=("now:" "before:--k 3")
PATTERNS=${PATTERNS:-"jittered poisson blue_noise lines5-0 lines5-30 lines5-60 lines10-0 lines10-30 lines10-45 lines10-80 strips range"}
mkdir -p "$OUT"
for p in $PATTERNS; do
  D="$OUT/$p"
  "$BIN" synth --out "$D/scenes" --scenes planes --sampling "$p" --seed "$SEED" --count "$COUNT" \
    --width 256 --height 192 2>/dev/null
  for s in "${SETTINGS[@]}"; do
    name=${s%%:*} flags=${s#*:}
    mkdir -p "$D/$name"
    # shellcheck disable=SC2086
    "$BIN" detect --no-timings --jobs 2 $flags "$D/scenes"/scene-*.ply \
      --report "$D/$name/ply.jsonl" 2>/dev/null || true
    "$BIN" eval --data "$D/scenes" --reports "$D/$name/ply.jsonl" --json "$D/$name/eval.json" \
      > "$D/$name/table.txt"
  done
done
python3 - "$OUT" "$PATTERNS" "${SETTINGS[@]}" > "$OUT/table.md" <<'EOF'
import json, sys
out, patterns, settings = sys.argv[1], sys.argv[2].split(), [s.split(":")[0] for s in sys.argv[3:]]
head = ["sampling", "points"]
for s in settings:
    head += [f"{s}: recall art / open", f"{s}: false holes (fragments)", f"{s}: per 1M points"]
print("| " + " | ".join(head) + " |")
print("|" + " --- |" * len(head))
for p in patterns:
    row = [p, None]
    for s in settings:
        f = json.load(open(f"{out}/{p}/{s}/eval.json"))["formats"][0]
        row[1] = f"{f['points']:,}"
        row += [f"{f['recall']['artifact']:.3f} / {f['recall']['opening']:.3f}",
                f"{f['spurious']} ({f['fragments']})",
                f"{f['spurious_per_million']:.2f}"]
    print("| " + " | ".join(row) + " |")
EOF
cat "$OUT/table.md"
