#!/usr/bin/env bash
# The independent expression check of the avatar (issue 14): published
# facial-expression classifiers that padface never trained or tuned on, run
# in node on the tfjs wasm backend (tools/classify; the model files ship in
# the npm packages, nothing is downloaded at run time beyond `npm install`):
#   human    @vladmandic/human's bundled emotion model (tools/classify/classify.js)
#   faceapi  @vladmandic/face-api's faceExpressionNet (classify-faceapi.js;
#            eighth round: a second opinion, another network and training set)
# CLASSIFY_WITH="human faceapi" (default: both) picks them; every image gets
# each one's verdict and each one's counts are printed.
#
#   scripts/classify-renders.sh categories [OUT]   the 7 category PAD renders
#   scripts/classify-renders.sh photos [OUT]       real JAFFE / CREMA-D faces vs
#                                                  the avatar driven raw by them
#   scripts/classify-renders.sh all [OUT]          both (default)
# OUT defaults to out/classify. Extra padface render flags (e.g. --gain 1)
# come from PADFACE_RENDER_FLAGS, flags of the raw path only (render
# --peps-of: --raw faps, --raw-gain G) from PADFACE_RAW_FLAGS. Prints one verdict line per image and the
# counts; the data set root is ../shared/data or $PADFACE_DATA.
# CLASSIFY_SUPERSAMPLE=N (categories): each render made at N times its size
# (PADFACE_RENDER_FLAGS' --size, default 640x480) and area-averaged down to
# it (tools/classify/downscale.js): the same faces without one
# rasterization's aliasing (seventh round: verdicts that flip between render
# sizes are the ones that flip here).
# CLASSIFY_MIRROR=1 (categories): each render is also classified mirrored
# left/right (tools/classify/mirror.js, OUT/mirror_*.png), counted apart
# (eleventh round: neither classifier is mirror-invariant, so a verdict that
# changes with the mirror is the classifier's handedness, not the face's).
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-all}"
OUT="${2:-out/classify}"
PADFACE="${PADFACE:-build/apps/padface/padface}"
DATA="${PADFACE_DATA:-../shared/data}"
read -r -a FLAGS <<< "${PADFACE_RENDER_FLAGS:-}"
# Flags of the raw path only (render --peps-of), e.g. "--raw faps" for the
# faithful raw path (landmark FAPs) or "--raw faps --raw-gain 2".
read -r -a RAW_FLAGS <<< "${PADFACE_RAW_FLAGS:-}"
case "$what" in categories|photos|all) ;; *)
  echo "usage: $0 [categories|photos|all] [OUT]" >&2; exit 2 ;; esac
[ -x "$PADFACE" ] || { echo "$0: $PADFACE not built (scripts/build.sh)" >&2; exit 1; }
command -v node >/dev/null || { echo "$0: node is not installed (apt-get install nodejs npm)" >&2; exit 1; }
read -r -a WITH <<< "${CLASSIFY_WITH:-human faceapi}"
for c in "${WITH[@]}"; do case "$c" in human|faceapi) ;; *)
  echo "$0: CLASSIFY_WITH: unknown classifier '$c' (human, faceapi)" >&2; exit 2 ;; esac; done
if [ ! -d tools/classify/node_modules/@vladmandic/human ] || [ ! -d tools/classify/node_modules/@vladmandic/face-api ] ||
   [ ! -d tools/classify/node_modules/@tensorflow/tfjs ]; then
  (cd tools/classify && npm install --no-audit --no-fund >/dev/null) ||
    { echo "$0: npm install in tools/classify failed" >&2; exit 1; }
fi
mkdir -p "$OUT"
# classify NAME IMAGE...: one verdict line per image from classifier NAME.
classify() {
  local who="$1"; shift
  case "$who" in
    human) node tools/classify/classify.js "$@" ;;
    faceapi) node tools/classify/classify-faceapi.js "$@" ;;
  esac
}
# The file suffix of a classifier's verdicts: none for human (as before).
sfx() { [ "$1" = human ] && echo "" || echo ".$1"; }

if [ "$what" != photos ]; then
  # The seven JAFFE categories at their PAD (DESIGN.md, paper Table 6).
  cats="NEU:neutral:0.03,-0.04,-0.07 HAP:happy:0.63,0.40,0.29 SAD:sad:-0.28,-0.12,-0.37
        ANG:angry:-0.59,0.08,0.47 DIS:disgust:-0.59,-0.01,0.40 FEA:fear:-0.08,0.18,-0.39
        SUR:surprise:0.41,0.55,0.19"
  files=()
  ss="${CLASSIFY_SUPERSAMPLE:-1}"
  [[ "$ss" =~ ^[1-4]$ ]] || { echo "$0: CLASSIFY_SUPERSAMPLE must be 1-4" >&2; exit 2; }
  size=640x480
  render_flags=()
  for ((i = 0; i < ${#FLAGS[@]}; i++)); do
    if [ "${FLAGS[i]}" = --size ]; then size="${FLAGS[i + 1]}"; i=$((i + 1)); else render_flags+=("${FLAGS[i]}"); fi
  done
  w="${size%x*}"; h="${size#*x}"
  for c in $cats; do
    IFS=: read -r code want pad <<< "$c"
    png="$OUT/cat_${code}_${want}.png"
    if [ "$ss" = 1 ]; then
      "$PADFACE" render --pad="$pad" --size "$size" "${render_flags[@]}" -o "$png" >/dev/null
    else
      "$PADFACE" render --pad="$pad" --size "$((w * ss))x$((h * ss))" "${render_flags[@]}" -o "$OUT/big_${code}.png" >/dev/null
      node tools/classify/downscale.js "$OUT/big_${code}.png" "$png" "$w" "$h"
    fi
    files+=("$png")
  done
  mirrored=()
  if [ "${CLASSIFY_MIRROR:-0}" = 1 ]; then
    for f in "${files[@]}"; do
      m="$OUT/mirror_$(basename "$f")"
      node tools/classify/mirror.js "$f" "$m"
      mirrored+=("$m")
    done
  fi
  for who in "${WITH[@]}"; do
  echo "== category renders [$who]: intended -> classifier verdict (score; all scores)"
  classify "$who" "${files[@]}" | tee "$OUT/categories$(sfx "$who").tsv" | awk -v who="$who" -F'\t' '
    { n = split($1, p, "_"); want = p[n]; sub(/\.png$/, "", want);
      ok = ($2 == want); hits += ok; total++;
      printf "  %-9s -> %-9s %s  %s%s\n", want, $2, $3, $4, ok ? "" : "   (miss)" }
    END { printf "  [%s] %d of %d category renders read as intended\n", who, hits, total }'
  if [ ${#mirrored[@]} -gt 0 ]; then
    echo "== the same renders mirrored [$who]"
    classify "$who" "${mirrored[@]}" | tee "$OUT/categories_mirror$(sfx "$who").tsv" | awk -v who="$who" -F'\t' '
      { n = split($1, p, "_"); want = p[n]; sub(/\.png$/, "", want);
        ok = ($2 == want); hits += ok; total++;
        printf "  %-9s -> %-9s %s%s\n", want, $2, $3, ok ? "" : "   (miss)" }
      END { printf "  [%s] %d of %d mirrored category renders read as intended\n", who, hits, total }'
  fi
  done
fi

if [ "$what" != categories ]; then
  [ -d "$DATA/jaffe/images" ] || { echo "$0: no $DATA/jaffe/images" >&2; exit 1; }
  # JAFFE: per subject, the first image of each posed expression, with the
  # subject's first neutral image as the neutral. CREMA-D: the middle frame
  # of each clip of actor 1001, the NEU clip's middle frame as the neutral.
  mkdir -p "$OUT/photos"
  : > "$OUT/photos/pairs.tsv"
  for subj in $(ls "$DATA/jaffe/images" | cut -d. -f1 | sort -u); do
    ne=$(ls "$DATA/jaffe/images/$subj".NE1.*.tiff | head -1)
    for ex in AN DI FE HA SA SU; do
      img=$(ls "$DATA/jaffe/images/$subj.${ex}1".*.tiff 2>/dev/null | head -1) || true
      [ -n "$img" ] || continue
      stem="$OUT/photos/jaffe_${subj}_${ex}"
      if "$PADFACE" render --peps-of "$img" --neutral "$ne" --parts "${FLAGS[@]}" "${RAW_FLAGS[@]}" -o "$stem.png" >"$stem.txt" 2>"$stem.err"; then
        printf '%s\t%s\n' "$stem" "$ex" >> "$OUT/photos/pairs.tsv"
      else
        echo "  (skipped $img: $(tail -1 "$stem.err"))"
      fi
    done
  done
  crema="$DATA/videos/crema-d"
  if [ -d "$crema" ]; then
    neu=$(ls "$crema"/*_NEU_*.flv | head -1)
    "$PADFACE" render --peps-of "$neu" --parts -o "$OUT/photos/crema_NEU.png" >/dev/null
    for clip in "$crema"/*.flv; do
      ex=$(basename "$clip" | cut -d_ -f3)
      [ "$ex" = NEU ] && continue
      stem="$OUT/photos/crema_$ex"
      if "$PADFACE" render --peps-of "$clip" --neutral "$OUT/photos/crema_NEU.photo.png" --parts "${FLAGS[@]}" \
          "${RAW_FLAGS[@]}" -o "$stem.png" >"$stem.txt" 2>"$stem.err"; then
        printf '%s\t%s\n' "$stem" "$ex" >> "$OUT/photos/pairs.tsv"
      else
        echo "  (skipped $clip: $(tail -1 "$stem.err"))"
      fi
    done
  fi
  list=()
  while IFS=$'\t' read -r stem ex; do list+=("$stem.photo.png" "$stem.raw.png"); done < "$OUT/photos/pairs.tsv"
  for who in "${WITH[@]}"; do
  classify "$who" "${list[@]}" > "$OUT/photos/verdicts$(sfx "$who").tsv"
  echo "== [$who] real face vs the avatar driven by its measured PEPs (raw path): classifier verdicts"
  awk -v who="$who" -F'\t' '
    NR == FNR { label[$1] = $2; next }
    { f = $1; v = $2; stem = f; sub(/\.(photo|raw)\.png$/, "", stem);
      if (f ~ /\.photo\.png$/) photo[stem] = v; else raw[stem] = v; order[stem] = ++k }
    END {
      for (s in order) sorted[order[s]] = s
      for (i = 1; i <= k; i++) { s = sorted[i]; if (!(s in photo) || !(s in raw) || seen[s]++) continue;
        n++; agree = (photo[s] == raw[s]); a += agree;
        per[photo[s]]++; hit[photo[s]] += agree; conf[photo[s] "|" raw[s]]++;
        split(s, parts, "/"); name = parts[length(parts)];
        printf "  %-16s posed %-4s face %-9s avatar %-9s%s\n", name, label[s], photo[s], raw[s], agree ? "  agree" : "" }
      printf "  per verdict on the real face: agreeing / faces (the avatar'"'"'s verdicts)\n"
      for (f in per) {
        line = "";
        for (c in conf) { split(c, fc, "|"); if (fc[1] == f) line = line " " fc[2] " " conf[c] }
        printf "    %-9s %2d / %2d  (%s )\n", f, hit[f], per[f], line }
      printf "  [%s] the avatar agrees with the real face on %d of %d\n", who, a, n
      # The ceiling: how often the classifier names the posed expression on
      # the real face itself (JAFFE AN DI FE HA SA SU, CREMA-D ANG DIS FEA HAP SAD).
      for (s in label) { want = posed[label[s]]; if (want == "" || !(s in photo)) continue;
        src = (s ~ /jaffe_/) ? "JAFFE" : "CREMA-D"; tot[src]++; if (photo[s] == want) ok[src]++ }
      for (src in tot) printf "  [%s] real %s faces read as the posed expression: %d of %d\n", who, src, ok[src], tot[src] }
    BEGIN { split("AN angry DI disgust FE fear HA happy SA sad SU surprise ANG angry DIS disgust FEA fear HAP happy SAD sad", m, " ");
      for (i = 1; i < length(m); i += 2) posed[m[i]] = m[i + 1] }' "$OUT/photos/pairs.tsv" "$OUT/photos/verdicts$(sfx "$who").tsv"
  done
fi
