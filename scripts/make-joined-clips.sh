#!/usr/bin/env bash
# Clips where a person's own neutral matters (issue 13, fourteenth round),
# made at evaluation time from the CREMA-D clips of actor 1001 (never
# committed): for each expressive clip X of ANG DIS FEA HAP SAD
#   NEU_then_X.mkv   the actor's NEU clip, then X
#   X_then_NEU.mkv   X, then the NEU clip (the causal read cannot use the
#                    calm face for X's frames; a two-pass read can)
# joined with ffmpeg's concat filter into FFV1 (lossless: the frames are the
# originals' decoded frames, at the originals' 30 fps), and parts.csv:
# clip,first_part,first_frames,second_part,second_frames (the frame counts
# ffprobe reports for the two sources).
# Usage: scripts/make-joined-clips.sh OUT_DIR   (needs ffmpeg and ffprobe:
# apt-get install ffmpeg; the data root ../shared/data or PADFACE_DATA)
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=${PADFACE_DATA:-../shared/data}
OUT=${1:?usage: make-joined-clips.sh OUT_DIR}
SRC=$DATA/videos/crema-d
command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null ||
  { echo "make-joined-clips: needs ffmpeg and ffprobe (apt-get install ffmpeg)" >&2; exit 1; }
[ -f "$SRC/1001_DFA_NEU_XX.flv" ] || { echo "make-joined-clips: no $SRC/1001_DFA_NEU_XX.flv" >&2; exit 1; }
mkdir -p "$OUT"
frames() {
  ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=nb_read_frames \
    -of csv=p=0 "$1"
}
join() {  # join A B OUT
  ffmpeg -v error -y -i "$1" -i "$2" \
    -filter_complex "[0:v]setpts=PTS-STARTPTS[a];[1:v]setpts=PTS-STARTPTS[b];[a][b]concat=n=2:v=1:a=0,fps=30[v]" \
    -map "[v]" -an -c:v ffv1 "$3"
}
neu=$SRC/1001_DFA_NEU_XX.flv
n_neu=$(frames "$neu")
echo "clip,first_part,first_frames,second_part,second_frames" >"$OUT/parts.csv"
for emo in ANG DIS FEA HAP SAD; do
  x=$SRC/1001_DFA_${emo}_XX.flv
  n_x=$(frames "$x")
  join "$neu" "$x" "$OUT/NEU_then_$emo.mkv"
  join "$x" "$neu" "$OUT/${emo}_then_NEU.mkv"
  echo "NEU_then_$emo,NEU,$n_neu,$emo,$n_x" >>"$OUT/parts.csv"
  echo "${emo}_then_NEU,$emo,$n_x,NEU,$n_neu" >>"$OUT/parts.csv"
done
for c in "$OUT"/*.mkv; do
  n=$(frames "$c")
  name=$(basename "$c" .mkv)
  want=$(awk -F, -v c="$name" '$1 == c { print $3 + $5 }' "$OUT/parts.csv")
  [ "$n" = "$want" ] || { echo "make-joined-clips: $c has $n frames, expected $want" >&2; exit 1; }
done
echo "make-joined-clips: $(ls "$OUT"/*.mkv | wc -l) clips in $OUT (parts.csv)"
