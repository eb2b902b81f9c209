#!/usr/bin/env bash
# Rebuilds the shipped models from JAFFE: the recipe that the test
# Database.ShippedModelsReproduceFromTheirRecipe checks.
#   1. the database with the hand-designed templates (models/pep_fap_hand.json)
#   2. templates calibrated on its observed FAPs   -> models/pep_fap.json
#   3. the database again with the calibrated templates
#   4. the PAD -> PEP model, paper protocol, seed 2007, with the category PEP
#      offsets (used where the neutral is the person's own; issue 13's ninth
#      round) -> models/pad_pep.json with the Table 7 report (docs/table7.md)
#      and Table 4 (docs/table4.md)
#   5. the learned stranger neutral: head-frame shapes of JAFFE and the faces/
#      sets (London neutral + smiling, Canada neutral), the tempered category
#      mixture (strength 0.25) with the mirror average for stills (the
#      defaults of neutral train) -> models/stranger_neutral.json
#      (test: StrangerNeutral.ShippedModelReproducesFromItsRecipe)
# Usage: scripts/train-models.sh [DATA_ROOT]   (default ../shared/data)
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-${PADFACE_DATA:-../shared/data}}"
scripts/build.sh >/dev/null
P=build/apps/padface/padface
W=build/models
mkdir -p "$W" docs
"$P" db build --jaffe "$DATA/jaffe" --pep-fap models/pep_fap_hand.json -o "$W/jaffe_db_hand.csv"
"$P" db calibrate "$W/jaffe_db_hand.csv" --pep-fap models/pep_fap_hand.json -o models/pep_fap.json
"$P" db build --jaffe "$DATA/jaffe" --pep-fap models/pep_fap.json -o "$W/jaffe_db.csv"
"$P" train "$W/jaffe_db.csv" --order 2 --seed 2007 --category-pep-offsets -o models/pad_pep.json --report docs/table7.md
"$P" db cluster "$W/jaffe_db.csv" --seed 2007 >docs/table4.md
"$P" neutral shapes --jaffe "$DATA/jaffe" --faces "$DATA/faces" -o "$W/face_shapes.csv"
"$P" neutral train "$W/face_shapes.csv" --category-mixture --mixture-strength 0.25 --mirror-average -o models/stranger_neutral.json
echo "models rebuilt; rebuild padface (scripts/build.sh) so that the compiled-in defaults follow"
