#!/bin/sh
# The synthetic check of the cross-view evidence (issue #11 item 5, docs/BENCHMARK.md):
# COUNT scenes of FAMILY from seed SEED, each rendered from VIEWS poses by
# `lacuna synth --views`, detected with `--poses`, scored by `lacuna eval`; prints the
# decisive share and the agreement over all scenes, then the decisive verdicts that
# disagree with the simulator's truth; artifacts seen through a gap (eval's
# `see_through`, the truth ill-defined for the evidence) are counted apart.
# usage: benches/evidence_synth.sh OUT FAMILY VIEWS COUNT SEED   (release build)
set -eu
L=${LACUNA:-target/release/lacuna}
out=$1; fam=$2; k=$3; n=$4; s0=$5
rm -rf "$out"; mkdir -p "$out/reports"
"$L" synth --out "$out" --views "$k" --count "$n" --seed "$s0" --scenes "$fam" 2>/dev/null
for d in "$out"/scene-*/; do
  b=$(basename "$d")
  "$L" detect "$d"frame-*.exr --poses "$d" --report "$out/reports/$b.jsonl" --no-timings >/dev/null 2>&1
  "$L" eval --data "$d" --reports "$out/reports/$b.jsonl" --json "$out/reports/$b.eval.json" >/dev/null
done
python3 - "$out" <<'PY'
import glob, json, sys
tot = [0, 0, 0]; art = [0, 0, 0]; ope = [0, 0, 0]; st = [0, 0, 0]; misses = []
for f in sorted(glob.glob(sys.argv[1] + '/reports/*.eval.json')):
    r = json.load(open(f))
    for fm in r['formats']:
        e = fm.get('evidence')
        if not e:
            continue
        tot = [tot[0] + e['holes'], tot[1] + e['decisive'], tot[2] + e['agree']]
        art = [a + b for a, b in zip(art, e['artifacts'])]
        ope = [a + b for a, b in zip(ope, e['openings'])]
        st = [a + b for a, b in zip(st, e.get('see_through', [0, 0, 0]))]
    for h in r['holes']:
        v = h.get('verdict')
        if h['label'] and not h['border'] and not h.get('see_through') and v in ('artifact', 'opening') and v != h['label']:
            misses.append((f.split('/')[-1].split('.')[0], h['input'].split('/')[-1], h['hole'],
                           h['label'], h['cause'], h['contour_points'], v))
print(f"holes {tot[0]}, decisive {tot[1]} ({tot[1] / max(1, tot[0]):.3f}), agree {tot[2]} "
      f"({tot[2] / max(1, tot[1]):.3f}); artifacts -> artifact/opening/none {art}, openings {ope}; "
      f"artifacts seen through a gap (apart) {st}")
for m in misses:
    print('miss', *m)
PY
