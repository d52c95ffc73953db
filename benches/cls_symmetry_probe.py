#!/usr/bin/env python3
"""Probe of a candidate single-view cue (issue #13 item 4, session 6): the point symmetry
of a hole's 3D outline about its centroid. Designed cutouts (circle, ellipse, slot,
rounded rectangle) are point-symmetric; dropout patches (harmonic or lobed outlines) are not.

    python3 benches/cls_symmetry_probe.py OUT

OUT is the folder of `bash benches/cls_train.sh data OUT NAME ...` runs with train_bench,
train_furn (seeds 0-199) and val_bench, val_furn (seeds 5000-5099, validation only). Fits a
numpy replica of `lacuna train` (the 23 features of the shipped model, l2 1, class-balanced
weights, z clipped at 4, missing values filled with the mean or 0; synth rows only) with and
without the candidate (variants: mean reflected distance over the mean radius, its 90th
percentile, in footprints) and prints validation AUC / balanced accuracy. Session 6: the
replica gives 0.951 / 0.870 and 0.962 / 0.883 without it (as the binary), +0.000 to +0.005
balanced accuracy with it: no gain, not built. docs/BENCHMARK.md, "Why the misses".
"""
import csv
import json
import math
import os
import sys

import numpy as np

F="torsion_entropy_64,tangent_entropy_64,nearer_share,farther_share,median_range_diff,island_range_diff,angular_perimeter,angular_area,compactness,convexity,roughness_1,roughness_4,roughness_16,turning_3d,planarity,depth_spread,continuity,step_share,far_rim,shadow_side,shadow_fit,shadow_width,incidence".split(',')
LOG={'angular_perimeter','angular_area'}
ZERO={'median_range_diff','island_range_diff'}
def objs(t):
    dec=json.JSONDecoder();i=0;out=[]
    while True:
        while i<len(t) and t[i].isspace(): i+=1
        if i>=len(t): return out
        o,i=dec.raw_decode(t,i); out.append(o)
def load(d):
    holes={}
    for n in sorted(os.listdir(d)):
        p=os.path.join(d,n)
        if n.endswith(('.json','.jsonl')):
            try: os_=objs(open(p).read())
            except ValueError: continue
            for o in os_:
                if not isinstance(o,dict) or 'views' not in o: continue
                for v in o['views']:
                    for h in v['holes']: holes[(o['input'],v['name'] or '',h['id'])]=(h,o['input'])
    rows=[]
    for n in sorted(os.listdir(d)):
        if n.endswith('.tsv'):
            for r in csv.reader(open(os.path.join(d,n)),delimiter='\t'):
                if not r or r[0]=='input' or r[0].startswith('#'): continue
                k=(r[0],r[1],int(r[2]))
                if k in holes and holes[k][0].get('score') is not None:
                    h,inp=holes[k]; f=dict(h['features']); 
                    rows.append((f,r[3]=='artifact',inp,h.get('contour'),r))
    return rows
def tr(n,v): return math.log(max(v,1e-12)) if n in LOG else v
def fit(rows,feats,extra,l2=1.0):
    X=[];y=[]
    cols=[]
    for n in feats:
        pres=[tr(n,r[0][n]) for r in rows if r[0].get(n) is not None]
        fill=0.0 if n in ZERO else np.mean(pres)
        col=np.array([tr(n,r[0][n]) if r[0].get(n) is not None else fill for r in rows])
        cols.append((n,fill,col.mean(),col.std() if col.std()>0 else 1.0))
    for e in extra:
        col=np.array([e(r) for r in rows]); cols.append((e,None,col.mean(),col.std() if col.std()>0 else 1))
    def design(rs):
        M=np.ones((len(rs),len(cols)+1))
        for j,(n,fill,m,s) in enumerate(cols):
            if callable(n): v=np.array([n(r) for r in rs])
            else: v=np.array([tr(n,r[0][n]) if r[0].get(n) is not None else fill for r in rs])
            M[:,j+1]=np.clip((v-m)/s,-4,4)
        return M
    X=design(rows); y=np.array([1.0 if r[1] else 0.0 for r in rows])
    na=y.sum(); no=len(y)-na; w=np.where(y==1,len(y)/(2*na),len(y)/(2*no))
    th=np.zeros(X.shape[1])
    for it in range(50):
        p=1/(1+np.exp(-X@th)); g=X.T@(w*(p-y)); H=(X*(w*p*(1-p))[:,None]).T@X
        g[1:]+=l2*th[1:]; H[np.arange(1,len(th)),np.arange(1,len(th))]+=l2
        st=np.linalg.solve(H+1e-9*np.eye(len(th)),g); th-=st
        if np.abs(st).max()<1e-10: break
    return lambda rs: 1/(1+np.exp(-design(rs)@th)), th
def bal(p,rs):
    y=np.array([r[1] for r in rs]); c=p>0.5
    return 0.5*(np.mean(c[y])+np.mean(~c[~y]))
def auc(p,rs):
    y=np.array([r[1] for r in rs]); a=p[y]; b=p[~y]
    return np.mean((a[:,None]>b[None,:])+0.5*(a[:,None]==b[None,:]))


def resample(c, n):
    P = np.array(c, float)
    Q = np.vstack([P, P[:1]])
    seg = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)])
    t = np.linspace(0, s[-1], n, endpoint=False)
    return np.stack([np.interp(t, s, Q[:, k]) for k in range(3)], axis=1), np.median(seg)


def symmetry(c):
    """{variant: value} of the outline's point symmetry (0: symmetric)."""
    if c is None or len(c) < 6:
        return {}
    R, fp = resample(c, 64)
    T, _ = resample(c, 512)
    cen = R.mean(0)
    rad = np.linalg.norm(R - cen, axis=1).mean()
    if not rad > 0 or not fp > 0:
        return {}
    d = np.sqrt((((2 * cen - R)[:, None, :] - T[None, :, :]) ** 2).sum(-1)).min(1)
    return {"symmetry": d.mean() / rad, "symmetry_p90": np.percentile(d, 90) / rad, "symmetry_fp": d.mean() / fp}


def main():
    out = sys.argv[1]
    train = load(out + "/train_bench/reports") + load(out + "/train_furn/reports")
    vals = {k: load(out + "/%s/reports" % k) for k in ["val_bench", "val_furn"]}
    for rows in [train] + list(vals.values()):
        for r in rows:
            r[0].update(symmetry(r[3]))
    for name, feats in [("F23", F)] + [("F23 + " + v, F + [v]) for v in ["symmetry", "symmetry_p90", "symmetry_fp"]]:
        predict, _ = fit(train, feats, [])
        cells = []
        for k, v in vals.items():
            p = predict(v)
            cells.append("%s AUC %.3f bal.acc %.3f" % (k, auc(p, v), bal(p, v)))
        print(name + ": " + "; ".join(cells))


if __name__ == "__main__":
    main()
