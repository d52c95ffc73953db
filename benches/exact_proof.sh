#!/usr/bin/env bash
# Proof that a speedup is exact: reports (--no-timings) and annotated PLY files of two lacuna
# binaries are byte-identical on data/, the 50 real 7-Scenes frames and the 120 held-out
# synth scenes (`lacuna synth --seed 10000 --count 120`).
#
#   bash benches/exact_proof.sh run BIN OUT     # outputs of BIN into OUT (hashes only for PLY)
#   bash benches/exact_proof.sh compare A B     # diff two OUT folders; exit 1 on any difference
#
# Needs the shared real data: LACUNA_SHARED (default /work/shared). The held-out synth scenes
# are generated once into $PROOF_SYNTH (default /tmp/lacuna-proof-heldout) by BIN itself.
set -u
cmd=${1:?run|compare}
if [ "$cmd" = compare ]; then
  A=${2:?}; B=${3:?}; bad=0
  for f in $(cd "$A" && ls *.jsonl *.json *.md5 2>/dev/null); do
    if ! cmp -s "$A/$f" "$B/$f"; then echo "DIFFERS: $f"; bad=1; fi
  done
  # The summary lines, without their wall-clock seconds.
  untimed() { sed -E 's/, [0-9.]+ s$//' "$1"; }
  for f in $(cd "$A" && ls *.err 2>/dev/null); do
    if ! cmp -s <(untimed "$A/$f") <(untimed "$B/$f"); then echo "DIFFERS: $f"; bad=1; fi
  done
  [ -f "$A/DONE" ] && [ -f "$B/DONE" ] || { echo "a run did not finish"; bad=1; }
  [ $bad = 0 ] && echo "identical: $(cd "$A" && ls *.jsonl *.json *.md5 *.err | wc -l) files (reports, PLY hashes, summary lines)"
  exit $bad
fi
BIN=$(realpath "${2:?BIN}"); OUT=${3:?OUT}; mkdir -p "$OUT"; OUT=$(realpath "$OUT")
cd "$(dirname "$0")/.."
SHARED=${LACUNA_SHARED:-/work/shared}
F=$SHARED/data/real/multiview/7scenes_tsdf_fusion/frames
K="--sensor 7scenes --fx 585 --fy 585 --cx 320 --cy 240"
SYN=${PROOF_SYNTH:-/tmp/lacuna-proof-heldout}
if [ ! -f "$SYN/scene-10119.exr" ]; then
  mkdir -p "$SYN" && "$BIN" synth --seed 10000 --count 120 --out "$SYN" > /dev/null 2>&1 || exit 2
fi
rm -f "$OUT/DONE"
nice "$BIN" detect $F/*.depth.png $K --jobs 2 --no-timings --report "$OUT/real.jsonl" 2> "$OUT/real.err"
mkdir -p "$OUT/realply"
nice "$BIN" detect $F/frame-00015*.depth.png $K --jobs 2 --no-timings -o "$OUT/realply" \
  --report "$OUT/real10.jsonl" 2>> "$OUT/real.err"
(cd "$OUT/realply" && md5sum *.ply > ../realply.md5 && rm -f *.ply)
mkdir -p "$OUT/hoply"
nice "$BIN" detect "$SYN"/*.exr --jobs 2 --no-timings -o "$OUT/hoply" --report "$OUT/heldout.jsonl" \
  2> "$OUT/heldout.err"
(cd "$OUT/hoply" && md5sum *.ply > ../hoply.md5 && rm -f *.ply)
: > "$OUT/data.err"
for f in data/beachball_singlepart.exr data/dragonStandRight_48.ply data/autzen_trim.laz \
  data/bunny/bun000.ply data/bunny/bun045.ply; do
  b=$(basename $f)
  nice "$BIN" detect $f --no-timings --report "$OUT/data-$b.json" -o "$OUT/data-$b.ply" 2>> "$OUT/data.err"
done
nice "$BIN" detect data/7scenes/*.depth.png $K --no-timings --report "$OUT/data-7s.jsonl" 2>> "$OUT/data.err"
(cd "$OUT" && md5sum data-*.ply > data-ply.md5 && rm -f data-*.ply)
echo done > "$OUT/DONE"
