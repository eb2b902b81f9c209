"""The table of scripts/eval-cnn.sh: padface against two published CNN
expression classifiers on the same images (see the script's header).
Usage: eval_cnn_table.py OUT_DIR EVAL_UNSEEN_DIR DATA_ROOT (prints markdown).
The helpers (category PAD, a CNN's verdict lines, the weighted PAD, the
correlation, the CREMA-D rows every 0.2 s) are tested in
tests/eval_cnn_table_test.py."""
import csv, glob, math, os, re, sys
from collections import Counter
CAT = {"ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEAR": (-0.08, 0.18, -0.39),
       "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
       "SUR": (0.41, 0.55, 0.19)}  # DESIGN.md, category PAD (paper Table 6)
EMO = {"angry": "ANG", "disgust": "DIS", "fear": "FEAR", "happy": "HAP", "neutral": "NEU", "sad": "SAD", "surprise": "SUR"}
JAFFE = {"AN": "ANG", "DI": "DIS", "FE": "FEAR", "HA": "HAP", "NE": "NEU", "SA": "SAD", "SU": "SUR"}
CNNS = [("human", "@vladmandic/human"), ("faceapi", "@vladmandic/face-api")]

def nearest(p, among=CAT):
    return min(among, key=lambda c: sum((a - b) ** 2 for a, b in zip(p, CAT[c])))
def corr(x, y):  # Pearson; NaN when either side is constant or has < 2 values
    n = len(x)
    if n < 2: return float("nan")
    mx = sum(x) / n; my = sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x); syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")
def cnn(path, o):  # {path relative to o: {category: probability}, or None for no face}
    out = {}
    for line in open(path):
        f = line.rstrip("\n").split("\t")
        stem = os.path.relpath(f[0], o)
        if len(f) >= 2 and f[1] == "noface":
            out[stem] = None; continue
        try:
            pr = {EMO[k]: float(v) for k, v in (kv.split("=") for kv in f[3].split(","))}
        except (IndexError, KeyError, ValueError):
            sys.exit(f"eval_cnn_table: {path}: not a classifier verdict line: {line.strip()!r}")
        if sorted(pr) != sorted(CAT):
            sys.exit(f"eval_cnn_table: {path}: needs a probability for each of the 7 categories: {line.strip()!r}")
        if not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in pr.values()) or abs(sum(pr.values()) - 1.0) > 0.1:
            sys.exit(f"eval_cnn_table: {path}: probabilities must be finite, in [0, 1] and sum to 1 (within 0.1: they are printed rounded): {line.strip()!r}")
        out[stem] = pr
    return out
def weighted(pr):
    return tuple(sum(pr[c] * CAT[c][i] for c in pr) for i in range(3))
def argmax(pr):
    return max(pr, key=pr.get)
def mean(xs, what):  # the mean of a non-empty list; else a clear exit naming what is missing
    xs = list(xs)
    if not xs: sys.exit(f"eval_cnn_table: no rows for {what} (run scripts/eval-cnn.sh again)")
    return sum(xs) / len(xs)
def rows(path):
    if not os.path.exists(path): return []
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r.get("state") != "lost" and r.get("P", "") != ""]
def at_times(r, step=0.2):  # the rows nearest t = 0, 0.2, 0.4, ... (by their timestamp)
    if not r or "timestamp" not in r[0]: return r
    ts = [float(x["timestamp"]) for x in r]; out = []; k = 0
    while k * step <= ts[-1] + 1e-9:
        out.append(min(range(len(ts)), key=lambda j: abs(ts[j] - k * step))); k += 1
    return [r[j] for j in sorted(set(out))]
def pad(r):
    return tuple(float(r[k]) for k in "PAD")
def fmt(x):
    return "n/a" if x != x else f"{x:.2f}"


def main(o, u, data):
    print("# padface against two published CNN expression classifiers (scripts/eval-cnn.sh)\n")

    # ---- JAFFE
    jaffe_imgs = sorted(os.path.splitext(os.path.basename(f))[0] for f in glob.glob(f"{data}/jaffe/images/*.tiff"))
    truth = {s: JAFFE[s.split(".")[1][:2]] for s in jaffe_imgs}
    def jaffe_row(name, contaminated, pairs, n_all):  # pairs: [(true, PAD, category)]
        acc = sum(c == t for t, p, c in pairs) / n_all
        r = [corr([p[i] for t, p, c in pairs], [CAT[t][i] for t, p, c in pairs]) for i in range(3)]
        print(f"| {name} | {contaminated} | {len(pairs)} / {n_all} | {fmt(r[0])} | {fmt(r[1])} | {fmt(r[2])} | {100 * acc:.1f}% |")
        return r, acc
    print("## JAFFE, all 213 images (7 classes)\n")
    print("| reader | trained on JAFFE? | read | P | A | D | 7-class accuracy |")
    print("|---|---|---|---|---|---|---|")
    summary = []
    for est, name, cont in [("jaffe_loso_categories.estimates.csv", "padface, no neutral (LOSO: stranger and PAD models without her)", "no (leave one subject out)"),
                            ("jaffe_with_categories.estimates.csv", "padface, her own NE images as neutral (LOSO)", "no (leave one subject out)")]:
        pairs = []
        for r in csv.DictReader(open(f"{u}/{est}")):
            p = pad(r); pairs.append((JAFFE[r["expression"][:2].upper()], p, nearest(p)))
        rr, acc = jaffe_row(name, cont, pairs, len(jaffe_imgs))
        summary.append(f"summary, JAFFE, {name}: P {rr[0]:.2f} A {rr[1]:.2f} D {rr[2]:.2f} accuracy {100 * acc:.1f}%")
    pairs = []
    for s in jaffe_imgs:
        r = rows(f"{o}/padface_jaffe_shipped/{s}.pad.csv")
        if r: p = pad(r[0]); pairs.append((truth[s], p, nearest(p)))
    rr, acc = jaffe_row("padface, no neutral, shipped models (`analyze` the stills)", "**yes** (PAD and stranger models)", pairs, len(jaffe_imgs))
    summary.append(f"summary, JAFFE, padface shipped (contaminated): P {rr[0]:.2f} A {rr[1]:.2f} D {rr[2]:.2f} accuracy {100 * acc:.1f}%")
    for key, label in CNNS:
        c = cnn(f"{o}/jaffe.{key}.tsv", o)
        got = {os.path.splitext(os.path.basename(k))[0]: v for k, v in c.items() if v}
        cont = "**very likely** (see its mirrored row)" if key == "faceapi" else "not known"
        for how, f in [("weighted", weighted), ("argmax", lambda pr: CAT[argmax(pr)])]:
            pairs = [(truth[s], f(got[s]), argmax(got[s])) for s in jaffe_imgs if s in got]
            rr, acc = jaffe_row(f"{label}, PAD {how}", cont, pairs, len(jaffe_imgs))
            summary.append(f"summary, JAFFE, {label} {how}: P {rr[0]:.2f} A {rr[1]:.2f} D {rr[2]:.2f} accuracy {100 * acc:.1f}%")
        if os.path.exists(f"{o}/jaffe_mirror.{key}.tsv"):
            got = {os.path.splitext(os.path.basename(k))[0]: v for k, v in cnn(f"{o}/jaffe_mirror.{key}.tsv", o).items() if v}
            pairs = [(truth[s], weighted(got[s]), argmax(got[s])) for s in jaffe_imgs if s in got]
            rr, acc = jaffe_row(f"{label}, PAD weighted, the images mirrored", cont, pairs, len(jaffe_imgs))
            summary.append(f"summary, JAFFE mirrored, {label} weighted: P {rr[0]:.2f} A {rr[1]:.2f} D {rr[2]:.2f} accuracy {100 * acc:.1f}%")
    print("\nAccuracy counts an image without a face as wrong; the correlations are over the images read. A CNN's accuracy is its argmax either way.\n")

    # ---- London
    ids = sorted(re.match(r"(\d{3})_03", f).group(1) for f in os.listdir(f"{data}/faces/london/neutral") if f.endswith("_03.jpg"))
    def london_row(name, cont, neu, smi):  # {id: (PAD or None, 2-class, 7-class)}
        n2 = sum(1 for i in ids if neu.get(i) and neu[i][1] == "NEU") + sum(1 for i in ids if smi.get(i) and smi[i][1] == "HAP")
        h7 = sum(1 for i in ids if smi.get(i) and smi[i][2] == "HAP"); n7 = sum(1 for i in ids if neu.get(i) and neu[i][2] == "NEU")
        both = [i for i in ids if neu.get(i) and smi.get(i)]
        above = sum(1 for i in both if smi[i][0][0] > neu[i][0][0])
        dn = [math.dist(neu[i][0], CAT["NEU"]) for i in ids if neu.get(i)]
        # Every photo counts (one without a face as wrong), smiles as neutrals.
        print(f"| {name} | {cont} | {100 * n2 / (2 * len(ids)):.1f}% | {h7} / {len(ids)} | {n7} / {len(ids)} | {above} / {len(both)} | {mean(dn, f'London neutrals, {name}'):.3f} |")
        summary.append(f"summary, London, {name}: 2-class {100 * n2 / (2 * len(ids)):.1f}%, smiles HAP {h7}/{len(ids)}, neutrals NEU {n7}/{len(ids)}, smile P above neutral {above}/{len(both)}")
    print("## London, 102 neutral + 102 smiling photos\n")
    print("| reader | trained on London? | 2-class accuracy (HAP vs NEU) | smiles argmax / nearest HAP (of 7) | neutrals NEU (of 7) | smile P > neutral P | neutral photos' mean distance from NEU |")
    print("|---|---|---|---|---|---|---|")
    def pf(p):
        return (p, nearest(p, ("HAP", "NEU")), nearest(p))
    neu = {}; smi = {}
    for i in ids:
        a, b = rows(f"{u}/london_default/{i}_03.pad.csv"), rows(f"{u}/london_default/{i}_08.pad.csv")
        if a: neu[i] = pf(pad(a[0]))
        if b: smi[i] = pf(pad(b[0]))
    london_row("padface, no neutral (`analyze`, 6 folds: stranger model without the fold)", "no (folds)", neu, smi)
    db = list(csv.DictReader(open(f"{u}/london_db.csv"))); est = list(csv.DictReader(open(f"{u}/london_with_default.csv")))
    if len(db) != len(est):
        sys.exit(f"eval_cnn_table: {u}/london_db.csv has {len(db)} rows but {u}/london_with_default.csv {len(est)}: run scripts/eval-cnn.sh again")
    neu = {}; smi = {}
    for d, x in zip(db, est):
        i = re.search(r"(\d{3})_0[38]\.jpg", d["image"]).group(1)
        (neu if d["expression"] == "NEU" else smi)[i] = pf(pad(x))
    london_row("padface, own neutral photo (`db build --list`, `estimate`)", "no", neu, smi)
    for key, label in CNNS:
        neu = {}; smi = {}
        for part, dst in [("neutral", neu), ("smiling", smi)]:
            for k, v in cnn(f"{o}/london_{part}.{key}.tsv", o).items():
                if v: dst[os.path.basename(k)[:3]] = (weighted(v), "HAP" if v["HAP"] > v["NEU"] else "NEU", argmax(v))
        london_row(f"{label} (P weighted)", "not known", neu, smi)
    print("\nA CNN's 2-class verdict is the larger of its happy and neutral probabilities, padface's the nearer of HAP and NEU. With the own neutral photo the neutral photo is measured against itself (every PEP 0).\n")

    # ---- Canada
    print("## Canada, 40 neutral photos\n")
    print("| reader | read NEU | mean distance from NEU | others |")
    print("|---|---|---|---|")
    names = sorted(os.path.splitext(f)[0] for f in os.listdir(f"{data}/faces/canada/neutral") if f.endswith(".jpg"))
    got = [pad(r[0]) for r in (rows(f"{u}/canada_default/{n}.pad.csv") for n in names) if r]
    oth = Counter(nearest(p) for p in got if nearest(p) != "NEU")
    cn = sum(nearest(p) == "NEU" for p in got)
    print(f"| padface, no neutral (4 folds, stranger model without the fold) | {cn} / {len(names)} | {mean((math.dist(p, CAT['NEU']) for p in got), 'Canada, padface'):.3f} | {dict(oth)} |")
    summary.append(f"summary, Canada, padface: {cn}/{len(names)} NEU")
    for key, label in CNNS:
        v = [x for x in cnn(f"{o}/canada.{key}.tsv", o).values() if x]
        cn = sum(argmax(x) == "NEU" for x in v)
        oth = Counter(argmax(x) for x in v if argmax(x) != "NEU")
        print(f"| {label} (argmax; PAD weighted) | {cn} / {len(names)} | {mean((math.dist(weighted(x), CAT['NEU']) for x in v), f'Canada, {label}'):.3f} | {dict(oth)} |")
        summary.append(f"summary, Canada, {label}: {cn}/{len(names)} NEU")
    print()

    # ---- CREMA-D
    print("## CREMA-D actor 1001, six clips (the clip's mean verdict)\n")
    EM6 = [("ANG", "ANG"), ("DIS", "DIS"), ("FEA", "FEAR"), ("HAP", "HAP"), ("NEU", "NEU"), ("SAD", "SAD")]
    print("| reader | " + " | ".join(e for e, _ in EM6) + " | right | NEU mean P | HAP highest P |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    def crema_row(name, means, verdict):
        right = sum(verdict[e] == t for e, t in EM6)
        hap = max(means, key=lambda e: means[e][0]) == "HAP"
        cells = " | ".join(f"{means[e][0]:+.2f},{means[e][1]:+.2f},{means[e][2]:+.2f} ({verdict[e]})" for e, _ in EM6)
        print(f"| {name} | {cells} | {right} / 6 | {means['NEU'][0]:+.3f} | {'yes' if hap else 'no'} |")
        summary.append(f"summary, CREMA-D, {name}: {right}/6 right, NEU P {means['NEU'][0]:+.3f}, HAP highest {'yes' if hap else 'no'}")
    for d, name in [(f"{u}/crema_one_pass", "padface, no neutral (default `analyze`)"), (f"{o}/padface_crema_neutral", "padface, the NEU clip as --neutral")]:
        means = {}
        for e, _ in EM6:
            r = at_times(rows(f"{d}/1001_DFA_{e}_XX.pad.csv"))
            means[e] = tuple(mean((float(x[k]) for x in r), f"{d}/1001_DFA_{e}_XX.pad.csv") for k in "PAD")
        crema_row(name, means, {e: nearest(means[e]) for e in means})
    for key, label in CNNS:
        c = cnn(f"{o}/crema.{key}.tsv", o)
        for how in ("mean probabilities' argmax", "mean weighted PAD's nearest"):
            means = {}; verdict = {}
            for e, _ in EM6:
                v = [x for k, x in c.items() if f"1001_DFA_{e}_XX" in k and x]
                mp = {cc: mean((x[cc] for x in v), f"CREMA-D {e}, {label}") for cc in CAT}
                means[e] = tuple(mean((weighted(x)[i] for x in v), f"CREMA-D {e}, {label}") for i in range(3))
                verdict[e] = argmax(mp) if how.startswith("mean prob") else nearest(means[e])
            crema_row(f"{label}, {how}", means, verdict)
    print("\nCells: the clip's mean P,A,D (a CNN's probability-weighted) and its verdict. padface's PAD rows nearest the CNN frames' times (every 0.2 s).\n")
    print("\n".join(summary))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: eval_cnn_table.py OUT_DIR EVAL_UNSEEN_DIR DATA_ROOT")
    main(*sys.argv[1:])
