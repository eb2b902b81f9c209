#!/usr/bin/env python3
"""The stranger neutral's error across PEPs on neutral faces (issue 13,
seventeenth round): measured (the raw PEPs of the NE images of a database
built against the stranger neutral, where every PEP should be 0, so all of
it is the neutral's error) against predicted (the mean of the database's
ncorr_ columns: the correlation under the stranger model's own posterior,
`db build --stranger ... --neutral-noise-full-covariance`).
Usage: scripts/neutral_error_correlation.py DB.csv   (e.g.
build/eval-unseen-full/jaffe_loso.csv from EVAL_UNSEEN_FLAGS=
--neutral-noise-full-covariance scripts/eval-unseen.sh)"""
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ne = [r for r in rows if r['expression'] == 'NE']
codes = ['1.1L','1.1R','1.2L','1.2R','1.3L','1.3R','3.1','3.2','3.4','4.1']
def corr(a, b):
    n=len(a); ma=sum(a)/n; mb=sum(b)/n
    sab=sum((x-ma)*(y-mb) for x,y in zip(a,b)); sa=math.sqrt(sum((x-ma)**2 for x in a)); sb=math.sqrt(sum((y-mb)**2 for y in b))
    return sab/(sa*sb) if sa>0 and sb>0 else float('nan')
def pred(r, a, b):
    k = f'ncorr_{a}_{b}' if f'ncorr_{a}_{b}' in r else f'ncorr_{b}_{a}'
    return float(r[k]) if r.get(k,'') != '' else float('nan')
print(len(ne), 'NE images')
pairs = [('1.1L','1.1R'),('1.2L','1.2R'),('1.3L','1.3R'),('1.1L','1.3L'),('1.1L','1.2L'),('1.1R','1.2R'),('1.1L','4.1'),('1.3L','4.1'),('3.2','4.1'),('3.1','3.2')]
print('| pair | measured (raw PEP on NE images) | predicted (mean ncorr) |')
for a,b in pairs:
    m = corr([float(r['raw_'+a]) for r in ne],[float(r['raw_'+b]) for r in ne])
    p = [pred(r,a,b) for r in ne]; p=[x for x in p if x==x]
    print(f'| {a} with {b} | {m:+.2f} | {sum(p)/len(p):+.2f} |')
rms = {c: math.sqrt(sum(float(r['raw_'+c])**2 for r in ne)/len(ne)) for c in codes}
def mean_share(c):
    # Rows without correlated noise (no stranger neutral) leave the cell empty.
    v = [float(r['nshare_'+c]) for r in ne if r.get('nshare_'+c, '') != '']
    return sum(v)/len(v) if v else float('nan')
sh = {c: mean_share(c) for c in codes}
print('RMS raw', {c: round(v,3) for c,v in rms.items()})
print('mean share', {c: round(v,3) for c,v in sh.items()})
