#!/usr/bin/env bash
# Issue 13's "as well as a CNN classifier", on the data here: two published
# CNN expression classifiers (tools/classify: @vladmandic/human's emotion
# model, @vladmandic/face-api's faceExpressionNet; node, wasm) next to
# padface, on the same images, scored the same way:
#   JAFFE   all 213 images: 7-class accuracy (padface: the nearest category of
#           its PAD; a CNN: its argmax), and the correlation of P, A, D with
#           the labelled category's PAD (DESIGN.md, Table 6); a CNN's PAD is
#           its probability-weighted category PAD ("weighted") and the PAD of
#           its argmax category ("argmax"); the CNNs also on the images
#           mirrored left / right (a network that learnt the photos themselves
#           loses more there than one that learnt expressions).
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
# they are missing: after a change to padface, EVAL_CNN_UNSEEN=1 (or remove
# that directory) so they are padface's current figures; EVAL_CNN_RERUN=1
# also re-runs the classifiers (cached in OUT/*.tsv: about 30 minutes).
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
command -v node >/dev/null || { echo "eval-cnn: node is not installed (apt-get install nodejs npm)" >&2; exit 1; }
command -v ffmpeg >/dev/null || { echo "eval-cnn: ffmpeg is not installed (apt-get install ffmpeg)" >&2; exit 1; }
"$PY" -c "import PIL" 2>/dev/null || { echo "eval-cnn: $PY has no PIL" >&2; exit 1; }
[ -x "$P" ] || scripts/build.sh >/dev/null
if [ ! -d tools/classify/node_modules/@vladmandic/human ] || [ ! -d tools/classify/node_modules/@vladmandic/face-api ] ||
   [ ! -d tools/classify/node_modules/@tensorflow/tfjs ]; then
  (cd tools/classify && npm install --no-audit --no-fund >/dev/null) ||
    { echo "eval-cnn: npm install in tools/classify failed" >&2; exit 1; }
fi
mkdir -p "$O"

echo "== padface, leakage-free (scripts/eval-unseen.sh) ==" >&2
if [ "${EVAL_CNN_RERUN:-0}" = 1 ] || [ "${EVAL_CNN_UNSEEN:-0}" = 1 ] || [ ! -s "$U/jaffe_loso_categories.estimates.csv" ] ||
   [ ! -s "$U/jaffe_with_categories.estimates.csv" ] || [ ! -s "$U/london_with_default.csv" ] ||
   [ ! -d "$U/london_default" ] || [ ! -d "$U/canada_default" ] || [ ! -d "$U/crema_one_pass" ]; then
  EVAL_UNSEEN_DIR="$U" scripts/eval-unseen.sh "$DATA" >"$O/eval-unseen.md"
fi

echo "== images as PNG, CREMA-D frames every 0.2 s ==" >&2
"$PY" - "$DATA" "$O/png" <<'PY'
import glob, os, sys
from PIL import Image
data, out = sys.argv[1:]
from PIL import ImageOps
for sub, pat in [("jaffe", "jaffe/images/*.tiff"), ("london_neutral", "faces/london/neutral/*.jpg"),
                 ("london_smiling", "faces/london/smiling/*.jpg"), ("canada", "faces/canada/neutral/*.jpg"),
                 ("jaffe_mirror", "jaffe/images/*.tiff")]:
    os.makedirs(f"{out}/{sub}", exist_ok=True)
    for f in sorted(glob.glob(f"{data}/{pat}")):
        dst = f"{out}/{sub}/{os.path.splitext(os.path.basename(f))[0]}.png"
        if not os.path.exists(dst):  # written whole or not at all (an interrupt leaves no half PNG)
            im = Image.open(f).convert("RGB")
            (ImageOps.mirror(im) if sub.endswith("_mirror") else im).save(dst + ".tmp", format="PNG")
            os.replace(dst + ".tmp", dst)
PY
for clip in "$DATA"/videos/crema-d/*.flv; do
  c=$(basename "$clip" .flv)
  if [ ! -s "$O/png/crema/$c/f0001.png" ]; then  # a clip's frames appear all at once (an interrupt leaves none)
    rm -rf "$O/png/crema/$c" "$O/png/crema/$c.tmp" && mkdir -p "$O/png/crema/$c.tmp"
    ffmpeg -loglevel error -y -i "$clip" -vf fps=5 "$O/png/crema/$c.tmp/f%04d.png"
    mv "$O/png/crema/$c.tmp" "$O/png/crema/$c"
  fi
done

echo "== the classifiers ==" >&2
for who in human faceapi; do
  js=tools/classify/classify.js; [ $who = faceapi ] && js=tools/classify/classify-faceapi.js
  for set in jaffe london_neutral london_smiling canada crema jaffe_mirror; do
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
"$P" analyze "$DATA"/jaffe/images/*.tiff --force -o "$O/padface_jaffe_shipped" >/dev/null 2>"$O/padface_jaffe_shipped.log" ||
  { tail -20 "$O/padface_jaffe_shipped.log" >&2; echo "eval-cnn: padface analyze of the JAFFE stills failed (log: $O/padface_jaffe_shipped.log)" >&2; exit 1; }
neu=$(ls "$DATA"/videos/crema-d/*_NEU_*.flv | head -1)
"$P" analyze "$DATA"/videos/crema-d/*.flv --force --neutral "$neu" -o "$O/padface_crema_neutral" >/dev/null 2>"$O/padface_crema_neutral.log" ||
  { tail -20 "$O/padface_crema_neutral.log" >&2; echo "eval-cnn: padface analyze of CREMA-D with --neutral failed (log: $O/padface_crema_neutral.log)" >&2; exit 1; }

"$PY" scripts/eval_cnn_table.py "$O" "$U" "$DATA" | tee "$O/table.md"
