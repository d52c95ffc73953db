#!/usr/bin/env python3
"""Per-cause calls of a model on `cls_train.sh` sets, without detecting again.

    python3 benches/cls_per_cause.py MODEL.json SET_DIR...

SET_DIR is a folder of benches/cls_train.sh (OUT/NAME: reports/{exr,ply}.jsonl,
eval.json, scenes/*.labels.json). Each labelled hole of eval.json is scored by MODEL
from the features of its report (the model's standardization, fill and clipping, as
`Model::predict`), and counted per format, label, cause and, for openings, what lies
behind them (the scene's labels JSON). Prints one Markdown table per set: holes, called
right, and the share called right. docs/BENCHMARK.md ("Why the misses") quotes it.
"""
import json
import math
import os
import sys

Z_CLIP = 4.0  # model::Z_CLIP


def score(model, feats):
    s = model["intercept"]
    for f in model["features"]:
        v = feats.get(f["name"])
        if v is None or not math.isfinite(v):
            x = f["fill"]
        else:
            x = math.log(max(v, 1e-12)) if f["transform"] == "log" else v
        z = (x - f["mean"]) / f["scale"]
        z = max(-Z_CLIP, min(Z_CLIP, z)) if math.isfinite(z) else 0.0
        s += f["coefficient"] * z
    return 1.0 / (1.0 + math.exp(-s))


def documents(path):
    """The JSON documents of a report file, one per line or pretty-printed one after another."""
    text, dec, i = open(path).read(), json.JSONDecoder(), 0
    while True:
        while i < len(text) and text[i].isspace():
            i += 1
        if i >= len(text):
            return
        doc, i = dec.raw_decode(text, i)
        yield doc


def main():
    model = json.load(open(sys.argv[1]))
    for d in sys.argv[2:]:
        feats = {}
        for fmt in ("exr", "ply"):
            for r in documents(os.path.join(d, "reports", f"{fmt}.jsonl")):
                name = os.path.basename(r["input"])
                for v in r["views"]:
                    for h in v["holes"]:
                        feats[(name, h["id"])] = h.get("features") or {}
        behind = {}
        ev = json.load(open(os.path.join(d, "eval.json")))
        rows = {}
        for h in ev["holes"]:
            if h.get("label") not in ("artifact", "opening") or h.get("border") or h.get("fragment"):
                continue
            name = os.path.basename(h["input"])
            f = feats.get((name, h["hole"]))
            if f is None:
                continue
            cause = h["cause"]
            if h["label"] == "opening":
                sc = h["scene"]
                if sc not in behind:
                    lab = json.load(open(os.path.join(d, "scenes", sc + ".labels.json")))
                    behind[sc] = {r["id"]: r.get("behind") for r in lab["regions"]}
                cause += ", " + (behind[sc].get(h["region"]) or "?") + " behind"
            p = score(model, f)
            right = (p >= model["threshold"]) == (h["label"] == "artifact")
            k = (h["format"], h["label"], cause)
            n, ok = rows.get(k, (0, 0))
            rows[k] = (n + 1, ok + right)
        print(f"\n{d}\n\n| format | label | cause | holes | called right | share |\n| --- | --- | --- | --- | --- | --- |")
        for k in sorted(rows):
            n, ok = rows[k]
            print(f"| {k[0]} | {k[1]} | {k[2]} | {n} | {ok} | {ok / n:.2f} |")


if __name__ == "__main__":
    main()
