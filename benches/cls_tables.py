#!/usr/bin/env python3
"""Markdown tables of docs/BENCHMARK.md "Classifier" from the eval.json files of
benches/cls_train.sh: python3 benches/cls_tables.py OUT SET... (SET/eval.json for
the model profile, SET/paper/eval.json for the paper profile when present)."""
import json, os, sys

out, sets = sys.argv[1], sys.argv[2:]

def load(path):
    return json.load(open(path)) if os.path.exists(path) else None

def f3(x):
    return "-" if x is None else f"{x:.3f}"

print("| set | format | recall art / open | scored art / open | model AUC | model bal.acc (0.5) | best size rule bal.acc (in-sample) | margin | paper AUC | paper bal.acc |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for s in sets:
    m = load(f"{out}/{s}/eval.json")
    p = load(f"{out}/{s}/paper/eval.json")
    for i, f in enumerate(m["formats"]):
        size = max(f["size_larger"]["calibrated"]["balanced_accuracy"],
                   f["size_smaller"]["calibrated"]["balanced_accuracy"])
        bal = f["score"]["balanced_accuracy"]
        pf = p["formats"][i] if p else None
        print(f"| {s} | {f['format']} | {f3(f['recall']['artifact'])} / {f3(f['recall']['opening'])} "
              f"| {int(f['scored']['artifact'])} / {int(f['scored']['opening'])} "
              f"| {f3(f['score']['auc'])} | {f3(bal)} | {f3(size)} | {bal - size:+.3f} "
              f"| {f3(pf['score']['auc'] if pf else None)} | {f3(pf['score']['balanced_accuracy'] if pf else None)} |")
print()
# per cause: one table of the share of the cause's holes called its class, one of
# the AUC of the cause against every hole of the other class (EXR / PLY per set);
# the holes column is the first set's
causes = []
for s in sets:
    for c in load(f"{out}/{s}/eval.json")["formats"][0]["causes"]:
        if (c["label"], c["cause"]) not in causes:
            causes.append((c["label"], c["cause"]))
for key in ("score_accuracy", "score_auc"):
    print(f"{key}:")
    print()
    print(f"| label | cause | {sets[0]} holes | " + " | ".join(sets) + " |")
    print("| --- | --- | --- |" + " --- |" * len(sets))
    for label, cause in causes:
        cells = []
        for i, s in enumerate(sets):
            fm = load(f"{out}/{s}/eval.json")["formats"]
            cc = [next((x for x in f["causes"] if x["cause"] == cause), None) for f in fm]
            def j(k, fmt):
                return " / ".join("-" if c is None or c.get(k) is None else fmt(c[k]) for c in cc)
            if i == 0:
                cells.append(j("holes", str))
            cells.append(j(key, f3))
        print(f"| {label} | {cause} | " + " | ".join(cells) + " |")
    print()
print()
# openings by what the sensor sees through them (labels.json `behind`): share
# called opening, EXR / PLY
print("| set | " + " | ".join(f"{c} ({b} behind)" for c in ("plate_opening", "shell_opening", "mesh_opening") for b in ("surface", "nothing")) + " |")
print("| --- |" + " --- |" * 6)
for s in sets:
    d = load(f"{out}/{s}/eval.json")
    regions = {}
    count = {}
    for h in d["holes"]:
        if h.get("label") != "opening" or h.get("score") is None or h.get("border"):
            continue
        if h["scene"] not in regions:
            lab = json.load(open(f"{out}/{s}/scenes/{h['scene']}.labels.json"))
            regions[h["scene"]] = {r["id"]: r for r in lab["regions"]}
        r = regions[h["scene"]].get(h["region"])
        k = (h["cause"], r.get("behind") if r else None, h["format"])
        right, n = count.get(k, (0, 0))
        count[k] = (right + (h["class"] == "opening"), n + 1)
    cells = []
    for c in ("plate_opening", "shell_opening", "mesh_opening"):
        for b in ("surface", "nothing"):
            cells.append(" / ".join(
                f"{count[(c, b, f)][0]}/{count[(c, b, f)][1]}" if (c, b, f) in count else "-"
                for f in ("exr", "ply")))
    print(f"| {s} | " + " | ".join(cells) + " |")
