#!/usr/bin/env python3
"""The honest measure (issue #11 item 6): the single-view classifier scored against the
real cross-view evidence labels of data/labels/, per source, with the size-only rule beside.

usage: benches/evidence_measure.py TRAIN_LABELS TEST_LABELS MODEL_REPORTS PAPER_REPORTS

Reports are `detect --report` JSON Lines of the same inputs WITHOUT --poses (the model's own
calls). For each labelled hole: the model's class (its call at the shipped threshold), its
score (artifact probability), the paper profile's score (irregularity, higher = artifact) and
size (angular area, steradians; higher = artifact). Balanced accuracy of the model and the
paper profile is that of their own calls; the size-only rule's threshold and direction are
chosen on TRAIN and applied to TEST (never tuned on TEST). ROC AUC by Mann-Whitney (ties 0.5).
"""
import json
import sys


def labels(path):
    out = {}
    lines = [l.rstrip('\n') for l in open(path) if l.strip() and not l.startswith('#')]
    for l in lines[1:]:
        i, v, h, lab = l.split('\t')
        out[(i, v or None, int(h))] = lab == 'artifact'
    return out


def holes(path):
    out = {}
    for line in open(path):
        r = json.loads(line)
        for v in r.get('views', []):
            for h in v['holes']:
                out[(r['input'], v['name'], h['id'])] = h
    return out


def auc(pos, neg):
    if not pos or not neg:
        return float('nan')
    s = 0.0
    for p in pos:
        for n in neg:
            s += 1.0 if p > n else 0.5 if p == n else 0.0
    return s / (len(pos) * len(neg))


def balanced(calls):
    """calls: list of (truth_artifact, called_artifact)."""
    a = [c for t, c in calls if t]
    o = [c for t, c in calls if not t]
    if not a or not o:
        return float('nan')
    return 0.5 * (sum(a) / len(a) + sum(1 - c for c in o) / len(o))


def size(h):
    return h['features'].get('angular_area') or h['area']


def best_size_rule(samples):
    """(threshold, larger_is_artifact) maximizing balanced accuracy on samples [(truth, size)]."""
    values = sorted({s for _, s in samples})
    cands = [values[0] - 1] + [(a + b) / 2 for a, b in zip(values, values[1:])] + [values[-1] + 1]
    best = (-1, None, True)
    for t in cands:
        for up in (True, False):
            ba = balanced([(tr, (s > t) == up) for tr, s in samples])
            if ba > best[0]:
                best = (ba, t, up)
    return best[1], best[2]


def main():
    train, test, model_path, paper_path = sys.argv[1:5]
    model, paper = holes(model_path), holes(paper_path)
    rows = []
    split_labels = {'train': labels(train), 'test': labels(test)}
    rule = None
    for split in ('train', 'test'):
        lab = split_labels[split]
        keys = [k for k in lab if k in model and k in paper]
        missing = len(lab) - len(keys)
        truth = [lab[k] for k in keys]
        m_calls = [(lab[k], model[k]['class'] == 'artifact') for k in keys]
        p_calls = [(lab[k], paper[k]['class'] == 'artifact') for k in keys]
        m_auc = auc([model[k]['score'] for k in keys if lab[k]], [model[k]['score'] for k in keys if not lab[k]])
        p_auc = auc([paper[k]['score'] for k in keys if lab[k]], [paper[k]['score'] for k in keys if not lab[k]])
        sizes = [(lab[k], size(model[k])) for k in keys]
        if split == 'train':
            rule = best_size_rule(sizes)
        t, up = rule
        s_calls = [(tr, (s > t) == up) for tr, s in sizes]
        sgn = 1 if up else -1
        s_auc = auc([sgn * s for tr, s in sizes if tr], [sgn * s for tr, s in sizes if not tr])
        rows.append((split, sum(truth), len(truth) - sum(truth), missing, m_auc, balanced(m_calls),
                     p_auc, balanced(p_calls), s_auc, balanced(s_calls)))
    print(f"size-only rule (chosen on train): artifact when angular area {'>' if rule[1] else '<'} {rule[0]:.3g} sr")
    print("| split | artifacts | openings | unmatched | model AUC | model bal. acc. | paper AUC | paper bal. acc. | size-only AUC | size-only bal. acc. |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print("| {} | {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |".format(*r))


main()
