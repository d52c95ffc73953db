#!/usr/bin/env python3
"""Strips a training folder down to what `lacuna train` reads, for data/training/.

    python3 benches/cls_strip.py SRC DST [FEATURE,...]

SRC: a folder of `detect --report` files (*.json, *.jsonl) and labels TSV files
(*.tsv, `input view hole label`). DST gets `reports.jsonl`: one object per input
with only the labeled holes' `id`, `class`, `contour_points` and `features` (only
the features listed, when a list is given), and `labels.tsv`: the labels that match
a hole, in the order of the sources. Inputs are renamed to their file name (the
folder is one source; its file names are distinct). The numbers are copied as JSON
text round-trips them (Python's float repr is the
shortest that reads back to the same double), so `lacuna train` fits the same
model on DST as on SRC. Standard library only.
"""
import json, os, sys

src, dst = sys.argv[1], sys.argv[2]
keep = sys.argv[3].split(",") if len(sys.argv) > 3 else None


def objects(text):
    dec, i, out = json.JSONDecoder(), 0, []
    while True:
        while i < len(text) and text[i].isspace():
            i += 1
        if i == len(text):
            return out
        obj, i = dec.raw_decode(text, i)
        out.append(obj)


reports, labels = [], []
for name in sorted(os.listdir(src)):
    path = os.path.join(src, name)
    if name.endswith((".json", ".jsonl")):
        try:
            reports += [o for o in objects(open(path).read()) if isinstance(o, dict) and "views" in o]
        except ValueError:
            pass  # not a report (a simulator's truth)
    elif name.endswith(".tsv"):
        header = None
        for line in open(path):
            line = line.rstrip("\n").rstrip("\r")
            if not line.strip() or line.startswith("#"):
                continue
            f = line.split("\t")
            if header is None:
                header = f
                continue
            labels.append((f[0], f[1], int(f[2]), f[3]))

wanted = {(i, v, h) for i, v, h, _ in labels}
holes = {}
out_reports = []
for r in reports:
    views = []
    for v in r["views"]:
        name = v.get("name")
        kept = []
        for h in v.get("holes", []):
            key = (r["input"], name or "", h["id"])
            if key in wanted:
                holes[key] = True
                o = {k: h[k] for k in ("id", "class", "contour_points", "features") if k in h}
                if keep is not None and "features" in o:
                    o["features"] = {k: v for k, v in o["features"].items() if k in keep}
                kept.append(o)
        if kept:
            views.append({"name": name, "holes": kept})
    if views:
        out_reports.append({"input": os.path.basename(r["input"]), "views": views})

os.makedirs(dst, exist_ok=True)
with open(os.path.join(dst, "reports.jsonl"), "w") as f:
    for r in out_reports:
        f.write(json.dumps(r, separators=(",", ":")) + "\n")
with open(os.path.join(dst, "labels.tsv"), "w") as f:
    f.write("input\tview\thole\tlabel\n")
    for i, v, h, l in labels:
        if (i, v, h) in holes:
            f.write(f"{os.path.basename(i)}\t{v}\t{h}\t{l}\n")
print(f"{dst}: {len(holes)} labeled holes of {len(labels)} labels", file=sys.stderr)
