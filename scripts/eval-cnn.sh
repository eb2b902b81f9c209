#!/usr/bin/env bash
# Issue 13's "as well as a CNN classifier", on the data here: two published
# CNN expression classifiers (tools/classify: @vladmandic/human's emotion
# model, @vladmandic/face-api's faceExpressionNet; node, wasm) next to
# padface, on the same images, scored the same way:
#   JAFFE   all 213 images: 7-class accuracy (padface: the nearest category of
#           its PAD; a CNN: its argmax), and the correlation of P, A, D with
#           the labelled category's PAD (DESIGN.md, Table 6); a CNN's PAD is
#           its probability-weighted category PAD ("weighted") and the PAD of
#           its argmax category ("argmax").
#   London  102 neutral + 102 smiling photos: 2-class accuracy (each photo
#           HAP or NEU, whichever is nearer / more probable) and the
#           2-category test of scripts/eval-unseen.sh (nearest of all 7 / the
#           argmax is HAP for a smile, NEU for a neutral), and the smile test
#           (the smiling photo's P above the same person's neutral photo's P).
#   Canada  40 neutral photos: the share read NEU (nearest / argmax).
#   CREMA-D actor 1001's six clips: the clip's mean verdict (a CNN on a frame
#           every 0.2 s, its mean probabilities' argmax and its mean weighted
#           PAD's nearest category; padface's mean PAD over the same times).
# padface is read without any neutral of the test person and trained
# without her (the leakage-free runs of scripts/eval-unseen.sh: JAFFE leave
# one subject out, London and Canada in folds whose stranger model never saw
# their people; CREMA-D's actor is in no model), and, where the set has one,
# with the person's own neutral (JAFFE: her NE images, LOSO; London: her
# neutral photo; CREMA-D: the NEU clip as --neutral). Also padface's
# shipped models on JAFFE (`analyze` on the stills: trained on all of JAFFE,
# so contaminated, as face-api on JAFFE very likely is; a CNN that scores
# its own training set is not a fair opponent and is marked so).
# Usage: scripts/eval-cnn.sh [DATA_ROOT]   (default ../shared/data)
# Outputs in out/eval-cnn/ (EVAL_CNN_DIR): the PNG copies, the classifiers'
# verdicts (*.tsv), padface's extra runs and the table (table.md, also on
# stdout). padface's fair runs are read from scripts/eval-unseen.sh's
# directory (EVAL_UNSEEN_DIR, default build/eval-unseen), run first when
# they are missing (EVAL_CNN_RERUN=1 to always run it).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-${PADFACE_DATA:-../shared/data}}"
P=build/apps/padface/padface
O="${EVAL_CNN_DIR:-out/eval-cnn}"
U="${EVAL_UNSEEN_DIR:-build/eval-unseen}"
PY="${PYTHON:-/usr/bin/python3}"
for d in jaffe/images faces/london/neutral faces/london/smiling faces/canada/neutral videos/crema-d; do
  [ -d "$DATA/$d" ] || { echo "eval-cnn: $DATA/$d missing" >&2; exit 1; }
done
command -v node >/dev/null || { echo "eval-cnn: node is not installed (scripts/install-deps.sh)" >&2; exit 1; }
command -v ffmpeg >/dev/null || { echo "eval-cnn: ffmpeg is not installed" >&2; exit 1; }
"$PY" -c "import PIL" 2>/dev/null || { echo "eval-cnn: $PY has no PIL" >&2; exit 1; }
[ -x "$P" ] || scripts/build.sh >/dev/null
if [ ! -d tools/classify/node_modules/@vladmandic/human ] || [ ! -d tools/classify/node_modules/@vladmandic/face-api ]; then
  (cd tools/classify && npm install --no-audit --no-fund >/dev/null) ||
    { echo "eval-cnn: npm install in tools/classify failed" >&2; exit 1; }
fi
mkdir -p "$O"

echo "== padface, leakage-free (scripts/eval-unseen.sh) ==" >&2
if [ "${EVAL_CNN_RERUN:-0}" = 1 ] || [ ! -s "$U/jaffe_loso_categories.estimates.csv" ] ||
   [ ! -s "$U/jaffe_with_categories.estimates.csv" ] || [ ! -s "$U/london_with_default.csv" ] ||
   [ ! -d "$U/london_default" ] || [ ! -d "$U/canada_default" ] || [ ! -d "$U/crema_one_pass" ]; then
  EVAL_UNSEEN_DIR="$U" scripts/eval-unseen.sh "$DATA" >"$O/eval-unseen.md"
fi

echo "== images as PNG, CREMA-D frames every 0.2 s ==" >&2
"$PY" - "$DATA" "$O/png" <<'PY'
import glob, os, sys
from PIL import Image
data, out = sys.argv[1:]
for sub, pat in [("jaffe", "jaffe/images/*.tiff"), ("london_neutral", "faces/london/neutral/*.jpg"),
                 ("london_smiling", "faces/london/smiling/*.jpg"), ("canada", "faces/canada/neutral/*.jpg")]:
    os.makedirs(f"{out}/{sub}", exist_ok=True)
    for f in sorted(glob.glob(f"{data}/{pat}")):
        dst = f"{out}/{sub}/{os.path.splitext(os.path.basename(f))[0]}.png"
        if not os.path.exists(dst):
            Image.open(f).convert("RGB").save(dst)
PY
for clip in "$DATA"/videos/crema-d/*.flv; do
  c=$(basename "$clip" .flv)
  mkdir -p "$O/png/crema/$c"
  [ -s "$O/png/crema/$c/f0001.png" ] || ffmpeg -loglevel error -y -i "$clip" -vf fps=5 "$O/png/crema/$c/f%04d.png"
done

echo "== the classifiers ==" >&2
for who in human faceapi; do
  js=tools/classify/classify.js; [ $who = faceapi ] && js=tools/classify/classify-faceapi.js
  for set in jaffe london_neutral london_smiling canada crema; do
    t="$O/${set}.$who.tsv"
    [ -s "$t" ] && [ "${EVAL_CNN_RERUN:-0}" != 1 ] && continue
    if [ $set = crema ]; then
      node "$js" "$O"/png/crema/*/*.png >"$t.tmp"
    else
      node "$js" "$O/png/$set"/*.png >"$t.tmp"
    fi
    mv "$t.tmp" "$t"
  done
done

echo "== padface's shipped models on the JAFFE stills (contaminated), CREMA-D with the NEU clip as neutral ==" >&2
"$P" analyze "$DATA"/jaffe/images/*.tiff --force -o "$O/padface_jaffe_shipped" >/dev/null 2>"$O/padface_jaffe_shipped.log"
neu=$(ls "$DATA"/videos/crema-d/*_NEU_*.flv | head -1)
"$P" analyze "$DATA"/videos/crema-d/*.flv --force --neutral "$neu" -o "$O/padface_crema_neutral" >/dev/null 2>"$O/padface_crema_neutral.log"

"$PY" - "$O" "$U" "$DATA" <<'PY' | tee "$O/table.md"
import csv, glob, math, os, re, sys
from collections import Counter
o, u, data = sys.argv[1:]
CAT = {"ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEAR": (-0.08, 0.18, -0.39),
       "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
       "SUR": (0.41, 0.55, 0.19)}  # DESIGN.md, category PAD (paper Table 6)
EMO = {"angry": "ANG", "disgust": "DIS", "fear": "FEAR", "happy": "HAP", "neutral": "NEU", "sad": "SAD", "surprise": "SUR"}
JAFFE = {"AN": "ANG", "DI": "DIS", "FE": "FEAR", "HA": "HAP", "NE": "NEU", "SA": "SAD", "SU": "SUR"}
CNNS = [("human", "@vladmandic/human"), ("faceapi", "@vladmandic/face-api")]

def nearest(p, among=CAT):
    return min(among, key=lambda c: sum((a - b) ** 2 for a, b in zip(p, CAT[c])))
def corr(x, y):
    n = len(x); mx = sum(x) / n; my = sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x); syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")
def cnn(path):  # {stem: {category: probability}} or None for no face
    out = {}
    for line in open(path):
        f = line.rstrip("\n").split("\t")
        stem = os.path.relpath(f[0], o)
        out[stem] = None if f[1] == "noface" else {EMO[k]: float(v) for k, v in (kv.split("=") for kv in f[3].split(","))}
    return out
def weighted(pr):
    return tuple(sum(pr[c] * CAT[c][i] for c in pr) for i in range(3))
def argmax(pr):
    return max(pr, key=pr.get)
def rows(path):
    if not os.path.exists(path): return []
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r.get("state") != "lost" and r.get("P", "") != ""]
def pad(r):
    return tuple(float(r[k]) for k in "PAD")
def fmt(x):
    return "n/a" if x != x else f"{x:.2f}"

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
    c = cnn(f"{o}/jaffe.{key}.tsv")
    got = {os.path.splitext(os.path.basename(k))[0]: v for k, v in c.items() if v}
    cont = "**very likely** (mirrored JAFFE: 47 -> 33 of 60)" if key == "faceapi" else "not known"
    for how, f in [("weighted", weighted), ("argmax", lambda pr: CAT[argmax(pr)])]:
        pairs = [(truth[s], f(got[s]), argmax(got[s])) for s in jaffe_imgs if s in got]
        rr, acc = jaffe_row(f"{label}, PAD {how}", cont, pairs, len(jaffe_imgs))
        summary.append(f"summary, JAFFE, {label} {how}: P {rr[0]:.2f} A {rr[1]:.2f} D {rr[2]:.2f} accuracy {100 * acc:.1f}%")
print("\nAccuracy counts an image without a face as wrong; the correlations are over the images read. A CNN's accuracy is its argmax either way.\n")

# ---- London
ids = sorted(re.match(r"(\d{3})_03", f).group(1) for f in os.listdir(f"{data}/faces/london/neutral") if f.endswith("_03.jpg"))
def london_row(name, cont, neu, smi):  # {id: (PAD or None, 2-class, 7-class)}
    n2 = sum(1 for i in ids if neu.get(i) and neu[i][1] == "NEU") + sum(1 for i in ids if smi.get(i) and smi[i][1] == "HAP")
    h7 = sum(1 for i in ids if smi.get(i) and smi[i][2] == "HAP"); n7 = sum(1 for i in ids if neu.get(i) and neu[i][2] == "NEU")
    both = [i for i in ids if neu.get(i) and smi.get(i)]
    above = sum(1 for i in both if smi[i][0][0] > neu[i][0][0])
    dn = [math.dist(neu[i][0], CAT["NEU"]) for i in ids if neu.get(i)]
    nsm = sum(1 for i in ids if i in smi); 
    print(f"| {name} | {cont} | {100 * n2 / (len(ids) + nsm):.1f}% | {h7} / {nsm} | {n7} / {len(ids)} | {above} / {len(both)} | {sum(dn) / len(dn):.3f} |")
    summary.append(f"summary, London, {name}: 2-class {100 * n2 / (len(ids) + nsm):.1f}%, smiles HAP {h7}/{nsm}, neutrals NEU {n7}/{len(ids)}, smile P above neutral {above}/{len(both)}")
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
neu = {}; smi = {}
for d, x in zip(db, est):
    i = re.search(r"(\d{3})_0[38]\.jpg", d["image"]).group(1)
    (neu if d["expression"] == "NEU" else smi)[i] = pf(pad(x))
london_row("padface, own neutral photo (`db build --list`, `estimate`)", "no", neu, smi)
for key, label in CNNS:
    neu = {}; smi = {}
    for part, dst in [("neutral", neu), ("smiling", smi)]:
        for k, v in cnn(f"{o}/london_{part}.{key}.tsv").items():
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
print(f"| padface, no neutral (4 folds, stranger model without the fold) | {cn} / {len(names)} | {sum(math.dist(p, CAT['NEU']) for p in got) / len(got):.3f} | {dict(oth)} |")
summary.append(f"summary, Canada, padface: {cn}/{len(names)} NEU")
for key, label in CNNS:
    v = [x for x in cnn(f"{o}/canada.{key}.tsv").values() if x]
    cn = sum(argmax(x) == "NEU" for x in v)
    oth = Counter(argmax(x) for x in v if argmax(x) != "NEU")
    print(f"| {label} (argmax; PAD weighted) | {cn} / {len(names)} | {sum(math.dist(weighted(x), CAT['NEU']) for x in v) / len(v):.3f} | {dict(oth)} |")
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
def at_times(r, step=0.2):  # the rows nearest t = 0, 0.2, 0.4, ...
    if not r or "timestamp" not in r[0]: return r
    ts = [float(x["timestamp"]) for x in r]; out = []; k = 0
    while k * step <= ts[-1] + 1e-9:
        out.append(min(range(len(ts)), key=lambda j: abs(ts[j] - k * step))); k += 1
    return [r[j] for j in sorted(set(out))]
for d, name in [(f"{u}/crema_one_pass", "padface, no neutral (default `analyze`)"), (f"{o}/padface_crema_neutral", "padface, the NEU clip as --neutral")]:
    means = {}
    for e, _ in EM6:
        r = at_times(rows(f"{d}/1001_DFA_{e}_XX.pad.csv"))
        means[e] = tuple(sum(float(x[k]) for x in r) / len(r) for k in "PAD")
    crema_row(name, means, {e: nearest(means[e]) for e in means})
for key, label in CNNS:
    c = cnn(f"{o}/crema.{key}.tsv")
    for how in ("mean probabilities' argmax", "mean weighted PAD's nearest"):
        means = {}; verdict = {}
        for e, _ in EM6:
            v = [x for k, x in c.items() if f"1001_DFA_{e}_XX" in k and x]
            mp = {cc: sum(x[cc] for x in v) / len(v) for cc in CAT}
            means[e] = tuple(sum(weighted(x)[i] for x in v) / len(v) for i in range(3))
            verdict[e] = argmax(mp) if how.startswith("mean prob") else nearest(means[e])
        crema_row(f"{label}, {how}", means, verdict)
print("\nCells: the clip's mean P,A,D (a CNN's probability-weighted) and its verdict. padface's PAD rows nearest the CNN frames' times (every 0.2 s).\n")
print("\n".join(summary))
PY
