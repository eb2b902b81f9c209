#!/usr/bin/env bash
# The no-neutral figures (issue 13): padface reading faces it has never seen
# without their neutral, every figure leakage-free.
#   1. JAFFE, leave one subject out: the held-out subject's images each
#      measured against the stranger neutral predicted from that image alone
#      by a model trained without her (db build --stranger loso:...), PAD by a
#      model trained on the other nine (db evaluate --observed); next to the
#      with-neutral figure and the old no-neutral figure (per-coordinate prior).
#   2. London smile test: the 102 people in 6 folds; each fold's photos
#      analysed alone (stills, no neutral) with a stranger model trained
#      without that fold's people.
#   3. CREMA-D without neutral: the six clips of actor 1001 (not in the
#      stranger model): the default (causal neutral, the category filter),
#      --prior neutral (the weak temporal prior, the default before round 4),
#      --clip-posterior (the clip's neutral first: the thirteenth round's
#      --two-pass), and the category prior per frame (the same); the
#      default is two passes since the fourteenth round (the same rows as
#      the causal read on these clips: scripts/eval-two-pass.sh).
#   4. Across performers (issue 13's table run on the sets here, its command
#      lines where they apply): London as a 2-category test (smiles nearest
#      HAP, neutral photos nearest NEU) with each person's own neutral photo
#      (db build --list, then estimate --prior categories and the default
#      prior, the table's rows 1-2) and without any neutral (analyze, the
#      default and --prior categories, the folds of 2.); the 40 Canada
#      neutral photos without a neutral (4 folds of 10 people, a stranger
#      model trained without them) nearest NEU; CREMA-D per clip is 3.
#   5. Amplitude: JAFFE leave one subject out with every held-out image's
#      expression 1.5 and 2 times as strong (db evaluate --pep-scale: the
#      own-neutral PEPs scaled and clamped; without the neutral the stranger
#      neutral's error kept as measured), with and without the neutral.
#   6. Where the category read goes (eleventh round): confusion matrices,
#      true category x nearest category of the estimated PAD (db evaluate
#      --estimates), for JAFFE LOSO without and with the own neutral (and
#      the per-category mean estimated PAD against the category PAD), London
#      as 2 x 7 (no neutral, own neutral); CREMA-D per clip is section 3.
#      The eleventh round's stranger PEP weights: EVAL_UNSEEN_FLAGS=
#      --stranger-blanket-confidence gives every figure before it (the
#      stranger neutral's blanket confidence applied on top of its per-PEP
#      uncertainty). The twelfth round's options (measured, not shipped):
#      EVAL_UNSEEN_FLAGS=--neutral-noise-per-pep-reference (each PEP's
#      neutral uncertainty weighed against its own model residual spread,
#      not 0.27) and/or --neutral-noise-correlated-pairs (a left / right pair
#      weighed by its neutral errors' correlation). The seventeenth round's
#      (measured, not shipped): EVAL_UNSEEN_FLAGS=--neutral-noise-full-covariance
#      (every PEP pair weighed by the stranger neutral's error correlation:
#      generalised least squares; use its own EVAL_UNSEEN_DIR).
# Usage: scripts/eval-unseen.sh [DATA_ROOT]   (default ../shared/data)
# Outputs and intermediate files in build/eval-unseen/ (EVAL_UNSEEN_DIR to
# change; the shapes and the with-neutral and old-prior databases are shared
# in build/eval-unseen/). EVAL_UNSEEN_DECISION_FLAGS: extra options of the
# PAD estimate for every run under the category prior (db evaluate --prior
# categories, with and without the neutral, and every analyze), e.g.
# --mixture-evidence (the eighteenth round: the category chosen by the PEPs'
# marginal likelihood). EVAL_UNSEEN_FLAGS: extra
# options for every no-neutral run (db build --stranger loso and analyze),
# e.g. EVAL_UNSEEN_FLAGS="--neutral-noise-sd 0" for the figures without the
# neutral's uncertainty. Every stranger model (JAFFE's per subject, London's
# per fold) is trained as the shipped one is (the defaults of neutral train:
# the tempered category mixture since the fifth round) and CREMA-D uses the
# shipped model, unless EVAL_UNSEEN_MIXTURE or EVAL_UNSEEN_MIXTURE_STRENGTH
# is set: EVAL_UNSEEN_MIXTURE=0 every model the single Gaussian (neutral
# train --no-category-mixture, the shipped kind of rounds 1-4),
# EVAL_UNSEEN_MIXTURE=1 or EVAL_UNSEEN_MIXTURE_STRENGTH=L the category
# mixture of strength L (default 0.25; 1: the full mixture); CREMA-D then
# uses a model of all the shapes so trained. EVAL_UNSEEN_MIRROR=0: every
# model without the mirror average (neutral train --no-mirror-average, the
# shipped kind of rounds 1-5; CREMA-D then with an all-shapes model so
# trained); 1 or unset: as shipped (the mirror average, sixth round).
# The category PEP offsets (eighth round; shipped since the ninth, used where
# the neutral is the person's own): unset, as shipped (db evaluate uses them
# on the with-neutral database, not with --observed; London and CREMA-D,
# stranger neutrals, never). EVAL_UNSEEN_PEP_OFFSETS=0: none anywhere (db
# evaluate --no-category-pep-offsets, analyze --no-category-pep-offsets: the
# figures before the ninth round); 1: db evaluate --category-pep-offsets for
# every JAFFE row, the no-neutral ones too (the eighth round's experiment;
# London and CREMA-D as shipped). Section 4's London with its own neutral
# (estimate --prior categories on the db build --list database, row 1 only;
# row 2, estimate's default, runs as shipped): unset, the database's
# neutral_mode decides (given: the offsets on); 0 --no-category-pep-offsets;
# 1 --category-pep-offsets.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-${PADFACE_DATA:-../shared/data}}"
P=build/apps/padface/padface
S=build/eval-unseen
W="${EVAL_UNSEEN_DIR:-$S}"
read -r -a X <<<"${EVAL_UNSEEN_FLAGS:-}"
read -r -a Y <<<"${EVAL_UNSEEN_DECISION_FLAGS:-}"
T=(); B=(); C=()
if [ "${EVAL_UNSEEN_MIXTURE:-}" = 0 ]; then
  [ -z "${EVAL_UNSEEN_MIXTURE_STRENGTH:-}" ] || { echo "eval-unseen: EVAL_UNSEEN_MIXTURE=0 (the single Gaussian) has no EVAL_UNSEEN_MIXTURE_STRENGTH" >&2; exit 1; }
  T=(--no-category-mixture); B=(--no-stranger-mixture)
elif [ "${EVAL_UNSEEN_MIXTURE:-}" = 1 ] || [ -n "${EVAL_UNSEEN_MIXTURE_STRENGTH:-}" ]; then
  L="${EVAL_UNSEEN_MIXTURE_STRENGTH:-0.25}"
  T=(--category-mixture --mixture-strength "$L"); B=(--stranger-mixture --mixture-strength "$L")
elif [ -n "${EVAL_UNSEEN_MIXTURE:-}" ]; then
  echo "eval-unseen: EVAL_UNSEEN_MIXTURE must be 0 or 1, got '$EVAL_UNSEEN_MIXTURE'" >&2; exit 1
fi
if [ "${EVAL_UNSEEN_MIRROR:-1}" = 0 ]; then
  T+=(--no-mirror-average); B+=(--no-stranger-mirror)
elif [ "${EVAL_UNSEEN_MIRROR:-1}" != 1 ]; then
  echo "eval-unseen: EVAL_UNSEEN_MIRROR must be 0 or 1, got '$EVAL_UNSEEN_MIRROR'" >&2; exit 1
fi
[ -x "$P" ] || scripts/build.sh >/dev/null
mkdir -p "$S" "$W"
E=(); M=()
if [ "${EVAL_UNSEEN_PEP_OFFSETS:-}" = 1 ]; then
  E=(--category-pep-offsets)
elif [ "${EVAL_UNSEEN_PEP_OFFSETS:-}" = 0 ]; then
  E=(--no-category-pep-offsets); M=(--no-category-pep-offsets)
elif [ -n "${EVAL_UNSEEN_PEP_OFFSETS:-}" ]; then
  echo "eval-unseen: EVAL_UNSEEN_PEP_OFFSETS must be 0 or 1, got '$EVAL_UNSEEN_PEP_OFFSETS'" >&2; exit 1
fi
for d in jaffe faces/london videos/crema-d; do
  [ -d "$DATA/$d" ] || { echo "eval-unseen: $DATA/$d missing" >&2; exit 1; }
done

echo "== shapes (dlib on JAFFE and faces/) ==" >&2
[ -s "$S/face_shapes.csv" ] || "$P" neutral shapes --jaffe "$DATA/jaffe" --faces "$DATA/faces" -o "$S/face_shapes.csv" >&2

echo "== 1. JAFFE ==" >&2
[ -s "$S/jaffe_db.csv" ] || "$P" db build --jaffe "$DATA/jaffe" -o "$S/jaffe_db.csv" >&2
# The stranger-measured database is rebuilt when the options or the PEP
# weighting (eleventh round: the stranger neutral's blanket confidence no
# longer applied on top of its per-PEP uncertainty; twelfth: each PEP's own
# residual spread as the reference) differ from its stamp.
stamp="pep-weights 12; ${B[*]:-} ${X[*]:-}"
{ [ -s "$W/jaffe_loso.csv" ] && [ "$(cat "$W/jaffe_loso.stamp" 2>/dev/null)" = "$stamp" ]; } || {
  "$P" db build --jaffe "$DATA/jaffe" --stranger "loso:$S/face_shapes.csv" "${B[@]}" "${X[@]}" -o "$W/jaffe_loso.csv" >&2
  echo "$stamp" >"$W/jaffe_loso.stamp"
}
[ -s "$S/jaffe_old.csv" ] || "$P" db build --jaffe "$DATA/jaffe" --stranger old -o "$S/jaffe_old.csv" >&2
for prior in neutral categories; do
  e=(); [ $prior = categories ] && e=("${E[@]}" "${Y[@]}")
  "$P" db evaluate "$S/jaffe_db.csv" --prior $prior "${e[@]}" --estimates "$W/jaffe_with_$prior.estimates.csv" >"$W/jaffe_with_$prior.md"
  "$P" db evaluate "$S/jaffe_db.csv" --observed "$W/jaffe_loso.csv" --prior $prior "${e[@]}" --estimates "$W/jaffe_loso_$prior.estimates.csv" >"$W/jaffe_loso_$prior.md"
  "$P" db evaluate "$S/jaffe_db.csv" --observed "$S/jaffe_old.csv" --prior $prior "${e[@]}" >"$W/jaffe_old_$prior.md"
done

echo "== 2. London smile test ==" >&2
mapfile -t people < <(ls "$DATA/faces/london/neutral" | sed -n 's/^\([0-9]\{3\}\)_03\.jpg$/\1/p')
folds=6
for ((f = 0; f < folds; f++)); do
  excl=(); imgs=()
  for ((i = f; i < ${#people[@]}; i += folds)); do
    excl+=(--exclude "london:${people[i]}")
    imgs+=("$DATA/faces/london/neutral/${people[i]}_03.jpg" "$DATA/faces/london/smiling/${people[i]}_08.jpg")
  done
  m="$W/london_fold$f.json"
  [ -s "$m" ] || "$P" neutral train "$S/face_shapes.csv" "${excl[@]}" "${T[@]}" -o "$m" >/dev/null
  for prior in neutral categories; do
    "$P" analyze "${imgs[@]}" --force --stranger-model "$m" --prior $prior "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/london_$prior" >/dev/null 2>"$W/london_$prior.log"
  done
done

echo "== 3. CREMA-D ==" >&2
if [ ${#T[@]} -gt 0 ]; then
  "$P" neutral train "$S/face_shapes.csv" "${T[@]}" -o "$W/all_shapes_model.json" >/dev/null
  C=(--stranger-model "$W/all_shapes_model.json")
fi
"$P" analyze "$DATA"/videos/crema-d/*.flv --force "${C[@]}" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/crema_one_pass" >/dev/null 2>"$W/crema.log"
"$P" analyze "$DATA"/videos/crema-d/*.flv --force --prior neutral "${C[@]}" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/crema_weak" >/dev/null 2>>"$W/crema.log"
"$P" analyze "$DATA"/videos/crema-d/*.flv --force --clip-posterior "${C[@]}" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/crema_two_pass" >/dev/null 2>>"$W/crema.log"
"$P" analyze "$DATA"/videos/crema-d/*.flv --force --clip-posterior --prior categories --no-temporal "${C[@]}" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/crema_categories" >/dev/null 2>>"$W/crema.log"

echo "== 4. across performers ==" >&2
# London with each person's own neutral photo: issue 13's table rows 1-2.
dl="$(cd "$DATA" && pwd)"
{
  echo "image,subject,expression"
  for id in "${people[@]}"; do
    echo "$dl/faces/london/neutral/${id}_03.jpg,london$id,NEU"
    [ -f "$dl/faces/london/smiling/${id}_08.jpg" ] && echo "$dl/faces/london/smiling/${id}_08.jpg,london$id,HAP"
  done
} >"$W/london_list.csv"
# A database built before the CSV named its neutral (no neutral_mode column) is rebuilt.
{ [ -s "$W/london_db.csv" ] && head -1 "$W/london_db.csv" | grep -q neutral_mode; } || "$P" db build --list "$W/london_list.csv" -o "$W/london_db.csv" >/dev/null 2>"$W/london_db.log"
N=()
[ "${EVAL_UNSEEN_PEP_OFFSETS:-}" = 1 ] && N=(--category-pep-offsets)
"$P" estimate --peps "$W/london_db.csv" --prior categories --ignore-extra-columns "${M[@]}" "${N[@]}" -o "$W/london_with_categories.csv" 2>/dev/null
"$P" estimate --peps "$W/london_db.csv" --ignore-extra-columns -o "$W/london_with_default.csv" 2>/dev/null
# London without neutral, the default (no --prior: the category prior per still).
for ((f = 0; f < folds; f++)); do
  imgs=()
  for ((i = f; i < ${#people[@]}; i += folds)); do
    imgs+=("$DATA/faces/london/neutral/${people[i]}_03.jpg" "$DATA/faces/london/smiling/${people[i]}_08.jpg")
  done
  "$P" analyze "${imgs[@]}" --force --stranger-model "$W/london_fold$f.json" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/london_default" >/dev/null 2>"$W/london_default.log"
done
# The Canada neutral photos, 4 folds of 10 people, each a stranger model without them.
mapfile -t canada < <(ls "$DATA/faces/canada/neutral" | sed -n 's/^\(.*\)\.jpg$/\1/p')
cfolds=4
for ((f = 0; f < cfolds; f++)); do
  excl=(); imgs=()
  for ((i = f; i < ${#canada[@]}; i += cfolds)); do
    excl+=(--exclude "canada:${canada[i]}")
    imgs+=("$DATA/faces/canada/neutral/${canada[i]}.jpg")
  done
  m="$W/canada_fold$f.json"
  [ -s "$m" ] || "$P" neutral train "$S/face_shapes.csv" "${excl[@]}" "${T[@]}" -o "$m" >/dev/null
  "$P" analyze "${imgs[@]}" --force --stranger-model "$m" "${M[@]}" "${X[@]}" "${Y[@]}" -o "$W/canada_default" >/dev/null 2>"$W/canada_default.log"
done

echo "== 5. amplitude ==" >&2
for scale in 1.5 2; do
  for prior in neutral categories; do
    e=(); [ $prior = categories ] && e=("${E[@]}" "${Y[@]}")
    "$P" db evaluate "$S/jaffe_db.csv" --prior $prior "${e[@]}" --pep-scale $scale >"$W/jaffe_with_${prior}_x$scale.md"
    "$P" db evaluate "$S/jaffe_db.csv" --observed "$W/jaffe_loso.csv" --prior $prior "${e[@]}" --pep-scale $scale >"$W/jaffe_loso_${prior}_x$scale.md"
  done
done

python3 - "$W" <<'PY'
import csv, math, os, re, sys
w = sys.argv[1]
CAT = {"ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEAR": (-0.08, 0.18, -0.39),
       "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
       "SUR": (0.41, 0.55, 0.19)}  # DESIGN.md, category PAD (paper Table 6)
def nearest(p):
    return min(CAT, key=lambda c: sum((a - b) ** 2 for a, b in zip(p, CAT[c])))

def jaffe(path):
    t = open(path).read()
    r = re.search(r"\| correlation, estimated vs labelled PAD \| ([-\d.]+) \| ([-\d.]+) \| ([-\d.]+) \|", t)
    s1 = re.search(r"\| labels inside \+-1 sigma \| (\d+)% \| (\d+)% \| (\d+)% \|", t)
    s2 = re.search(r"\| labels inside \+-2 sigma \| (\d+)% \| (\d+)% \| (\d+)% \|", t)
    acc = re.search(r"nearest-category accuracy over the 7 expressions: ([\d.]+)%", t)
    n = re.search(r"\((\d+) images\)", t)
    return r.groups(), s1.groups(), s2.groups(), acc.group(1), n.group(1)

print("## 1. JAFFE, leave one subject out (PAD model trained on the other nine subjects)\n")
print("| neutral of the held-out subject | prior | images | P | A | D | 7-class accuracy | inside 1 sigma P/A/D | inside 2 sigma P/A/D |")
print("|---|---|---|---|---|---|---|---|---|")
for what, f in [("her own NE images (with neutral)", "with"),
                ("none: learned stranger model trained without her (new)", "loso"),
                ("none: per-coordinate prior neutral_face.json (old)", "old")]:
    for prior in ("neutral", "categories"):
        r, s1, s2, acc, n = jaffe(f"{w}/jaffe_{f}_{prior}.md")
        print(f"| {what} | {prior} | {n} | {r[0]} | {r[1]} | {r[2]} | {acc}% | {'/'.join(s1)}% | {'/'.join(s2)}% |")
print("\nThe old prior was made from all of JAFFE (the held-out subject included), so its figure is, if anything, optimistic.\n")

def rows(path):
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r["state"] != "lost" and r["P"] != ""]

print("## 2. London smile test (102 people, each photo alone, no neutral; 6 folds, stranger model trained without the fold)\n")
print("| prior | smiling P > neutral P | mean |neutral PAD - NEU| | mean P neutral / smiling | photos without a face |")
print("|---|---|---|---|---|")
for prior in ("neutral", "categories"):
    d = f"{w}/london_{prior}"
    above = total = missing = 0; dist = []; pn = []; ps = []
    for name in sorted(os.listdir(d)):
        m = re.match(r"^(\d{3})_03\.pad\.csv$", name)
        if not m: continue
        a, b = rows(f"{d}/{name}"), rows(f"{d}/{m.group(1)}_08.pad.csv")
        if not a or not b:
            missing += 1; continue
        p0 = [float(a[0][k]) for k in "PAD"]; p1 = [float(b[0][k]) for k in "PAD"]
        total += 1; above += p1[0] > p0[0]
        dist.append(math.dist(p0, CAT["NEU"])); pn.append(p0[0]); ps.append(p1[0])
    print(f"| {prior} | {above} / {total} | {sum(dist)/len(dist):.3f} | {sum(pn)/len(pn):.2f} / {sum(ps)/len(ps):.2f} | {missing} |")
print("\nTargets: smiling P above neutral P for >= 95 of 102; neutral photos within 0.15 of NEU on average.\n")

print("## 3. CREMA-D actor 1001 without neutral (mean PAD over the tracked frames of each clip)\n")
print("| run | " + " | ".join(["ANG", "DIS", "FEA", "HAP", "NEU", "SAD"]) + " | NEU mean P | HAP highest P | nearest category right |")
print("|---|---|---|---|---|---|---|---|---|---|")
for run, d in [("default (two passes: here the causal read, category filter)", "crema_one_pass"),
               ("--prior neutral (causal neutral, weak temporal prior; the default before round 4)", "crema_weak"),
               ("--clip-posterior (the clip's neutral first, category filter)", "crema_two_pass"),
               ("--clip-posterior --prior categories --no-temporal", "crema_categories")]:
    means = {}
    for emo in ["ANG", "DIS", "FEA", "HAP", "NEU", "SAD"]:
        r = rows(f"{w}/{d}/1001_DFA_{emo}_XX.pad.csv")
        means[emo] = tuple(sum(float(x[k]) for x in r) / len(r) for k in "PAD")
    truth = {"ANG": "ANG", "DIS": "DIS", "FEA": "FEAR", "HAP": "HAP", "NEU": "NEU", "SAD": "SAD"}
    right = sum(nearest(means[e]) == truth[e] for e in means)
    hap_best = max(means, key=lambda e: means[e][0]) == "HAP"
    cells = " | ".join(f"{means[e][0]:+.2f},{means[e][1]:+.2f},{means[e][2]:+.2f} ({nearest(means[e])})" for e in means)
    print(f"| {run} | {cells} | {means['NEU'][0]:+.3f} | {'yes' if hap_best else 'no'} | {right} / 6 |")
print("\nCells: mean P,A,D (nearest category of the 7). Targets: NEU mean P within 0.1 of 0, HAP highest P, nearest category right for >= 4 of 6.")
for run, d in [("default", "crema_one_pass"), ("--prior neutral", "crema_weak"), ("--clip-posterior", "crema_two_pass"),
               ("--clip-posterior --prior categories --no-temporal", "crema_categories")]:
    got = []
    for emo, truth in [("ANG", "ANG"), ("DIS", "DIS"), ("FEA", "FEAR"), ("HAP", "HAP"), ("NEU", "NEU"), ("SAD", "SAD")]:
        r = rows(f"{w}/{d}/1001_DFA_{emo}_XX.pad.csv")
        m = tuple(sum(float(x[k]) for x in r) / len(r) for k in "PAD")
        got.append(f"{emo} {'right' if nearest(m) == truth else 'as ' + nearest(m)}")
    print(f"summary, CREMA-D per clip, {run}: " + ", ".join(got))

print("\n## 4. Across performers: London as a 2-category test, Canada neutrals\n")
print("| run | smiling photos nearest HAP | neutral photos nearest NEU | 2-category accuracy | smiles with P > 0 | photos without a face |")
print("|---|---|---|---|---|---|")
def two_cat(pairs):  # [(expression, PAD or None)]
    hap = sum(1 for e, p in pairs if e == "HAP" and p and nearest(p) == "HAP")
    neu = sum(1 for e, p in pairs if e == "NEU" and p and nearest(p) == "NEU")
    nh = sum(1 for e, p in pairs if e == "HAP"); nn = sum(1 for e, p in pairs if e == "NEU")
    pos = sum(1 for e, p in pairs if e == "HAP" and p and p[0] > 0)
    miss = sum(1 for e, p in pairs if not p)
    return hap, nh, neu, nn, pos, miss
def with_neutral(est):
    db = list(csv.DictReader(open(f"{w}/london_db.csv")))
    e = list(csv.DictReader(open(f"{w}/{est}")))
    return [(d["expression"], tuple(float(x[k]) for k in "PAD")) for d, x in zip(db, e)]
def no_neutral(d):
    out = []
    for name in sorted(os.listdir(f"{w}/{d}")):
        m = re.match(r"^\d{3}_(03|08)\.pad\.csv$", name)
        if not m: continue
        r = rows(f"{w}/{d}/{name}")
        out.append(("NEU" if m.group(1) == "03" else "HAP", tuple(float(r[0][k]) for k in "PAD") if r else None))
    return out
summary = {}
for run, pairs in [("own neutral photo: `db build --list`, `estimate --prior categories` (issue table row 1)", with_neutral("london_with_categories.csv")),
                   ("own neutral photo: the same, default prior (row 2)", with_neutral("london_with_default.csv")),
                   ("no neutral: `analyze` the photos, default (row 3; stills)", no_neutral("london_default")),
                   ("no neutral: `analyze --prior categories`", no_neutral("london_categories")),
                   ("no neutral: `analyze --prior neutral`", no_neutral("london_neutral"))]:
    hap, nh, neu, nn, pos, miss = two_cat(pairs)
    summary[run] = (hap, nh, neu, nn)
    print(f"| {run} | {hap} / {nh} | {neu} / {nn} | {100 * (hap + neu) / (nh + nn):.1f}% | {pos} / {nh} | {miss} |")
print("\nWith the own neutral photo the neutral photo is measured against itself (every PEP 0), so only the smiles test anything there.\n")
can = []
for name in sorted(os.listdir(f"{w}/canada_default")):
    if not name.endswith(".pad.csv"): continue
    r = rows(f"{w}/canada_default/{name}")
    can.append(tuple(float(r[0][k]) for k in "PAD") if r else None)
got = [p for p in can if p]
cn = sum(1 for p in got if nearest(p) == "NEU")
cd = sum(math.dist(p, CAT["NEU"]) for p in got) / len(got)
from collections import Counter
other = Counter(nearest(p) for p in got if nearest(p) != "NEU")
print(f"Canada neutral photos, no neutral (`analyze`, default; 4 folds, stranger model without the fold): {cn} / {len(got)} nearest NEU, mean distance from NEU {cd:.3f}, mean P {sum(p[0] for p in got) / len(got):+.3f}; others read {dict(other)}; {len(can) - len(got)} without a face.\n")
for run, (hap, nh, neu, nn) in summary.items():
    print(f"summary, London 2-category, {run}: smiles HAP {hap}/{nh}, neutrals NEU {neu}/{nn}")
print(f"summary, Canada neutrals without neutral: {cn}/{len(got)} NEU, {cd:.3f} from NEU")

print("\n## 5. Amplitude: JAFFE leave one subject out, the held-out expression scaled (`db evaluate --pep-scale`)\n")
print("| neutral | prior | scale | P | A | D | 7-class accuracy | inside 2 sigma P/A/D |")
print("|---|---|---|---|---|---|---|---|")
amp = []
for what, f in [("own NE images", "with"), ("none (stranger, LOSO)", "loso")]:
    for prior in ("neutral", "categories"):
        for scale in ("1", "1.5", "2"):
            path = f"{w}/jaffe_{f}_{prior}.md" if scale == "1" else f"{w}/jaffe_{f}_{prior}_x{scale}.md"
            r, s1, s2, acc, n = jaffe(path)
            print(f"| {what} | {prior} | {scale} | {r[0]} | {r[1]} | {r[2]} | {acc}% | {'/'.join(s2)}% |")
            if prior == "categories":
                amp.append(f"summary, amplitude, {what}, categories, x{scale}: P {r[0]} A {r[1]} D {r[2]} accuracy {acc}%")
print("\nWith the own neutral the held-out PEPs are multiplied by the scale and clamped to [-1, 1]; without it the expression (the with-neutral PEPs) is scaled and the stranger neutral's error kept.\n")
print("\n".join(amp))

print("\n## 6. Where the category read goes: confusion matrices (true category x nearest category of the estimated PAD)\n")
ORDER = ["ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"]
JAFFE = {"AN": "ANG", "DI": "DIS", "FE": "FEAR", "HA": "HAP", "NE": "NEU", "SA": "SAD", "SU": "SUR"}
def matrix(title, pairs, rows_order):  # pairs: [(true, PAD)]
    print(f"{title}\n")
    print("| true \\ nearest | " + " | ".join(ORDER) + " | right |")
    print("|---" * (len(ORDER) + 2) + "|")
    m = {t: Counter() for t in rows_order}
    for t, p in pairs:
        m[t][nearest(p)] += 1
    for t in rows_order:
        n = sum(m[t].values())
        print(f"| {t} | " + " | ".join(str(m[t][c]) for c in ORDER) + f" | {m[t][t]} / {n} |")
    wrong = Counter(); right = 0
    for t, p in pairs:
        if nearest(p) == t: right += 1
        else: wrong[nearest(p)] += 1
    nw = sum(wrong.values())
    to = ", ".join(f"{c} {k}" for c, k in wrong.most_common())
    print()
    return right, len(pairs), nw, to, m
def jaffe_pairs(path):
    out = []
    for r in csv.DictReader(open(path)):
        out.append((JAFFE[r["expression"][:2].upper()], tuple(float(r[k]) for k in "PAD")))
    return out
summ = []
for what, f in [("no neutral (stranger, LOSO)", "loso"), ("own neutral", "with")]:
    pairs = jaffe_pairs(f"{w}/jaffe_{f}_categories.estimates.csv")
    right, n, nw, to, m = matrix(f"JAFFE leave one subject out, category prior, {what} ({len(pairs)} images):", pairs, ORDER)
    print("| true | n | mean estimated P, A, D | category P, A, D | estimated - category |")
    print("|---|---|---|---|---|")
    for t in ORDER:
        ps = [p for c, p in pairs if c == t]
        mu = [sum(p[i] for p in ps) / len(ps) for i in range(3)]
        print(f"| {t} | {len(ps)} | {mu[0]:+.2f}, {mu[1]:+.2f}, {mu[2]:+.2f} | {CAT[t][0]:+.2f}, {CAT[t][1]:+.2f}, {CAT[t][2]:+.2f} | "
              f"{mu[0] - CAT[t][0]:+.2f}, {mu[1] - CAT[t][1]:+.2f}, {mu[2] - CAT[t][2]:+.2f} |")
    print()
    summ.append(f"summary, confusion, JAFFE {what}: {right}/{n} right; the {nw} wrong go to {to}")
lon = {}
for run, pairs in [("no neutral, `analyze` default", no_neutral("london_default")),
                   ("own neutral, `estimate --prior categories`", with_neutral("london_with_categories.csv"))]:
    pairs = [(e, p) for e, p in pairs if p]
    right, n, nw, to, m = matrix(f"London, {run} ({len(pairs)} photos):", pairs, ["HAP", "NEU"])
    summ.append(f"summary, confusion, London {run}: missed smiles go to {dict(m['HAP'] - Counter({'HAP': m['HAP']['HAP']}))}, missed neutrals to {dict(m['NEU'] - Counter({'NEU': m['NEU']['NEU']}))}")
print("CREMA-D actor 1001, default run: each clip's mean PAD and its nearest category (section 3's first row).\n")
print("\n".join(summ))
PY
