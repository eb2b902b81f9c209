#!/usr/bin/env python3
"""Fear vs surprise on JAFFE (issue 13 item 5): which measurement separates them.

Usage: dominance_fe_su.py DB_CSV
  DB_CSV: `padface db build --jaffe ...` output (build/models/jaffe_db.csv from
  scripts/train-models.sh): per image the 18 PEPs and the observed low-level
  FAPs (F<n>, in the neutral's FAPU) they are solved from.

Prints
  1. per candidate measurement, on the FE and SU images: the means, Cohen's d
     (difference of means over the pooled sd) and the AUC (the probability
     that a random FE image has the higher value; 0.5 = no separation);
  2. a leave-one-subject-out FE-vs-SU classification (two-class linear
     discriminant with a shrunk pooled covariance, trained on the other 9
     subjects' FE and SU images) from (a) the 18 PEPs, (b) the PEPs plus each
     candidate, (c) the PEPs plus all candidates;
  3. all 7 categories from the 18 PEPs by the same discriminant, leave one
     subject out: per-category recall, and the D correlation if each image
     took its predicted category's mean labelled D (what reading the category
     right would give D).
Candidates (subject's L/R averaged; FAP signs as MPEG-4: F31-F36 raise the
brow, F19/F20 close the upper lid, F21/F22 raise the lower lid, F3 opens the
jaw, F4 lowers the upper lip middle, F5 raises the lower lip middle, F6/F7
stretch the lip corners):
  brow shape: inner raise F31/32, middle F33/34, outer F35/36, inner - outer,
  inner - middle, squeeze F37/38; lids: upper F19/20, lower F21/22, aperture
  (lower - upper is tension); mouth: stretch F6/7, jaw F3, lip opening
  F5 - F4, stretch - jaw.
Standard library only.
"""
import csv
import math
import statistics
import sys

PEPS = ["1.1L", "1.1R", "1.2L", "1.2R", "1.3L", "1.3R", "2.1L", "2.1R", "2.2L", "2.2R",
        "2.3L", "2.3R", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"]


def avg(r, a, b):
    return 0.5 * (float(r[a]) + float(r[b]))


def candidates(r):
    c = {}
    have = lambda *k: all(x in r and r[x] != "" for x in k)
    if have("F31", "F32"): c["brow inner raise (F31/32)"] = avg(r, "F31", "F32")
    if have("F33", "F34"): c["brow middle raise (F33/34)"] = avg(r, "F33", "F34")
    if have("F35", "F36"): c["brow outer raise (F35/36)"] = avg(r, "F35", "F36")
    if have("F31", "F32", "F35", "F36"):
        c["brow shape: inner - outer"] = avg(r, "F31", "F32") - avg(r, "F35", "F36")
    if have("F31", "F32", "F33", "F34"):
        c["brow shape: inner - middle"] = avg(r, "F31", "F32") - avg(r, "F33", "F34")
    if have("F37", "F38"): c["brow squeeze (F37/38)"] = avg(r, "F37", "F38")
    if have("F19", "F20"): c["upper lid close (F19/20)"] = avg(r, "F19", "F20")
    if have("F21", "F22"): c["lower lid raise (F21/22)"] = avg(r, "F21", "F22")
    if have("F19", "F20", "F21", "F22"):
        c["lid tension: lower raise + upper close"] = avg(r, "F21", "F22") + avg(r, "F19", "F20")
        c["lid tension: lower raise - upper close"] = avg(r, "F21", "F22") - avg(r, "F19", "F20")
    if have("F6", "F7"): c["lip stretch (F6/7)"] = avg(r, "F6", "F7")
    if have("F3"): c["jaw open (F3)"] = float(r["F3"])
    if have("F4", "F5"): c["lip opening (F5 - F4)"] = float(r["F5"]) - float(r["F4"])
    if have("F6", "F7", "F3"):
        c["stretch - jaw (F6/7 - F3)"] = avg(r, "F6", "F7") - float(r["F3"])
    return c


def auc(pos, neg):
    wins = sum((p > n) + 0.5 * (p == n) for p in pos for n in neg)
    return wins / (len(pos) * len(neg))


def solve(a, b):
    n = len(a)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        m[col], m[piv] = m[piv], m[col]
        for r in range(n):
            if r != col and m[col][col] != 0:
                f = m[r][col] / m[col][col]
                for k in range(col, n + 1):
                    m[r][k] -= f * m[col][k]
    return [m[i][n] / m[i][i] for i in range(n)]


def lda_loso(samples, keys, shrink=0.3):
    """samples: (subject, is_fe, features dict). Leave-one-subject-out accuracy."""
    subjects = sorted({s for s, _, _ in samples})
    right = 0
    for held in subjects:
        train = [(y, [f[k] for k in keys]) for s, y, f in samples if s != held]
        test = [(y, [f[k] for k in keys]) for s, y, f in samples if s == held]
        n = len(keys)
        # standardise on the training set
        mu = [statistics.fmean(x[i] for _, x in train) for i in range(n)]
        sd = [statistics.pstdev([x[i] for _, x in train]) or 1.0 for i in range(n)]
        z = lambda x: [(x[i] - mu[i]) / sd[i] for i in range(n)]
        tr = [(y, z(x)) for y, x in train]
        m1 = [statistics.fmean(x[i] for y, x in tr if y) for i in range(n)]
        m0 = [statistics.fmean(x[i] for y, x in tr if not y) for i in range(n)]
        cov = [[0.0] * n for _ in range(n)]
        for y, x in tr:
            m = m1 if y else m0
            for i in range(n):
                for j in range(n):
                    cov[i][j] += (x[i] - m[i]) * (x[j] - m[j]) / (len(tr) - 2)
        for i in range(n):
            for j in range(n):
                cov[i][j] = (1 - shrink) * cov[i][j] + (shrink * (i == j))
        w = solve(cov, [m1[i] - m0[i] for i in range(n)])
        c = sum(w[i] * 0.5 * (m1[i] + m0[i]) for i in range(n))
        for y, x in test:
            zx = z(x)
            right += (sum(w[i] * zx[i] for i in range(n)) > c) == y
    return right / len(samples)


def main():
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    samples = []
    for r in rows:
        if r["expression"] not in ("FE", "SU"):
            continue
        feats = {p: float(r[p]) for p in PEPS}
        feats.update(candidates(r))
        feats["label D"] = float(r["D"])
        samples.append((r["subject"], r["expression"] == "FE", feats))
    fe = [f for _, y, f in samples if y]
    su = [f for _, y, f in samples if not y]
    print(f"JAFFE FE {len(fe)} images, SU {len(su)} images, "
          f"{len({s for s, _, _ in samples})} subjects")
    print(f"labelled D: FE mean {statistics.fmean(f['label D'] for f in fe):+.3f}, "
          f"SU mean {statistics.fmean(f['label D'] for f in su):+.3f}")
    names = PEPS + [k for k in fe[0] if k not in PEPS and k != "label D"]
    print(f"\n{'measurement':42s} {'FE mean':>8s} {'SU mean':>8s} {'d':>6s} {'AUC':>5s}")
    for k in names:
        a = [f[k] for f in fe]
        b = [f[k] for f in su]
        sp = math.sqrt((statistics.pvariance(a) * len(a) + statistics.pvariance(b) * len(b))
                       / (len(a) + len(b)))
        d = (statistics.fmean(a) - statistics.fmean(b)) / sp if sp > 0 else float("nan")
        print(f"{k:42s} {statistics.fmean(a):+8.3f} {statistics.fmean(b):+8.3f} {d:+6.2f} "
              f"{auc(a, b):5.2f}")
    cands = [k for k in names if k not in PEPS]
    print("\nleave-one-subject-out FE vs SU accuracy (linear discriminant, shrinkage 0.3):")
    base = lda_loso(samples, PEPS)
    print(f"  the 18 PEPs: {100 * base:.1f}%")
    for k in cands:
        print(f"  PEPs + {k:40s}: {100 * lda_loso(samples, PEPS + [k]):.1f}%")
    print(f"  PEPs + all {len(cands)} candidates: {100 * lda_loso(samples, PEPS + cands):.1f}%")
    raw = [k for k in cands if "(" in k and "-" not in k.split("(")[1]]
    print(f"  the candidates' raw FAPs alone ({len(raw)}): {100 * lda_loso(samples, raw):.1f}%")
    seven_class(rows)


def lda7_loso(rows, keys, shrink=0.3):
    """7-class linear discriminant (shared shrunk covariance, equal priors),
    leave one subject out. Returns (predictions, truths) in row order."""
    pred, truth = [], []
    subjects = sorted({r["subject"] for r in rows})
    classes = sorted({r["expression"] for r in rows})
    n = len(keys)
    for held in subjects:
        train = [r for r in rows if r["subject"] != held]
        mu = [statistics.fmean(float(r[k]) for r in train) for k in keys]
        sd = [statistics.pstdev([float(r[k]) for r in train]) or 1.0 for k in keys]
        z = lambda r: [(float(r[k]) - mu[i]) / sd[i] for i, k in enumerate(keys)]
        means = {c: [statistics.fmean(z(r)[i] for r in train if r["expression"] == c)
                     for i in range(n)] for c in classes}
        cov = [[0.0] * n for _ in range(n)]
        for r in train:
            x, m = z(r), means[r["expression"]]
            for i in range(n):
                for j in range(n):
                    cov[i][j] += (x[i] - m[i]) * (x[j] - m[j]) / (len(train) - len(classes))
        for i in range(n):
            for j in range(n):
                cov[i][j] = (1 - shrink) * cov[i][j] + shrink * (i == j)
        w = {c: solve(cov, means[c]) for c in classes}
        for r in rows:
            if r["subject"] != held:
                continue
            x = z(r)
            score = {c: sum(w[c][i] * (x[i] - 0.5 * means[c][i]) for i in range(n))
                     for c in classes}
            pred.append(max(score, key=score.get))
            truth.append(r)
    return pred, truth


def pearson(x, y):
    mx, my = statistics.fmean(x), statistics.fmean(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    return sxy / math.sqrt(sum((a - mx) ** 2 for a in x) * sum((b - my) ** 2 for b in y))


def seven_class(rows):
    pred, truth = lda7_loso(rows, PEPS)
    classes = sorted({r["expression"] for r in rows})
    right = sum(p == t["expression"] for p, t in zip(pred, truth))
    print(f"\n7 categories from the 18 PEPs by a linear discriminant (leave one subject out, "
          f"shrinkage 0.3): accuracy {100 * right / len(pred):.1f}% ({right}/{len(pred)})")
    for c in classes:
        got = [p for p, t in zip(pred, truth) if t["expression"] == c]
        print(f"  {c}: {sum(g == c for g in got)}/{len(got)} right; read as "
              + ", ".join(f"{k} {got.count(k)}" for k in classes if got.count(k) and k != c))
    # D if each image took its predicted category's mean label D (training
    # subjects' labels would be the fair choice; the category means of all
    # labels differ from them by little): the ceiling a category read gives D.
    mean_d = {c: statistics.fmean(float(r["D"]) for r in rows if r["expression"] == c)
              for c in classes}
    d_hat = [mean_d[p] for p in pred]
    d = [float(t["D"]) for t in truth]
    print(f"  D correlation if each image's D were its predicted category's mean label D: "
          f"{pearson(d_hat, d):.2f}")


if __name__ == "__main__":
    main()
