#!/usr/bin/env bash
# End-to-end checks of the padface CLI: outputs and exit codes
# (0 success, 1 failure, 2 bad usage). Usage: cli_test.sh PADFACE SOURCE_ROOT
set -u
PADFACE="$1"
SRC="$2"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
passed=0
failed=0

check() {  # check NAME EXPECTED_RC CMD... ; stdout in $TMP/out, stderr in $TMP/err
  local name="$1" want="$2"
  shift 2
  "$@" >"$TMP/out" 2>"$TMP/err"
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL $name: exit $rc, expected $want"; sed 's/^/  stderr: /' "$TMP/err" | head -5
    failed=$((failed + 1)); return 1
  fi
  passed=$((passed + 1)); return 0
}
expect_out() {  # expect_out NAME REGEX (on stdout of the last check)
  if grep -Eq -- "$2" "$TMP/out"; then passed=$((passed + 1)); else
    echo "FAIL $1: stdout does not match '$2'"; sed 's/^/  stdout: /' "$TMP/out" | head -5
    failed=$((failed + 1)); fi
}
expect_err() {
  if grep -Eq -- "$2" "$TMP/err"; then passed=$((passed + 1)); else
    echo "FAIL $1: stderr does not match '$2'"; sed 's/^/  stderr: /' "$TMP/err" | head -5
    failed=$((failed + 1)); fi
}

check "emotion happy" 0 "$PADFACE" emotion happy
[ "$(cat "$TMP/out")" = "0.55 0.24 0.28" ] && passed=$((passed + 1)) || {
  echo "FAIL emotion happy printed '$(cat "$TMP/out")'"; failed=$((failed + 1)); }
check "emotion rm:angry" 0 "$PADFACE" emotion rm:angry
expect_out "emotion rm:angry" "^-0.51 0.59 0.25$"
check "nearest words" 0 "$PADFACE" emotion 0.5,0.2,0.3 -n 2
expect_out "nearest words" "^paper +Optimism +0.50 +0.21 +0.35 +0.051"
check "nearest all vocabularies" 0 "$PADFACE" emotion 0.63,0.40,0.29 --vocab all -n 1
expect_out "nearest jaffe" "^jaffe +HAP .* 0.000$"
check "emotion list" 0 "$PADFACE" emotion --list --vocab jaffe
[ "$(wc -l <"$TMP/out")" -eq 7 ] && passed=$((passed + 1)) || { echo "FAIL list count"; failed=$((failed + 1)); }
check "unknown word" 1 "$PADFACE" emotion flabbergasted
expect_err "unknown word" "unknown emotion word"
check "bad PAD" 2 "$PADFACE" emotion 0.5,x,0.3
check "bad vocab" 2 "$PADFACE" emotion happy --vocab klingon
check "no subcommand" 2 "$PADFACE"
check "unknown subcommand" 2 "$PADFACE" bogus
check "unknown flag" 2 "$PADFACE" forward --emotion happy --bogus
check "help" 0 "$PADFACE" --help
for sub in emotion questionnaire forward fit train cameras; do
  check "$sub --help" 0 "$PADFACE" "$sub" --help
  expect_out "$sub --help" "Usage:"
done

check "questionnaire answers" 0 "$PADFACE" questionnaire --answers 3,1,-4,-1,2,2,2,-2,-1,0,0,3
expect_out "questionnaire answers" "^0.3750 0.1875 -0.6250$"
check "questionnaire out of range" 2 "$PADFACE" questionnaire --answers 5,0,0,0,0,0,0,0,0,0,0,0
check "questionnaire interactive" 0 bash -c "printf '3\n1\n-4\n-1\n2\nseven\n2\n2\n-2\n-1\n0\n0\n3\n' | '$PADFACE' questionnaire"
expect_out "questionnaire interactive" "^0.3750 0.1875 -0.6250$"
expect_err "questionnaire re-asks" "please enter an integer"
check "questionnaire input ends" 1 bash -c "printf '1\n2\n' | '$PADFACE' questionnaire"
expect_err "questionnaire input ends" "after 2 of 12"

check "forward happy" 0 "$PADFACE" forward --emotion happy
expect_out "forward happy PEP table" "^3.2 +0.[0-9]+ +corners bent up"
expect_out "forward happy FAP table" "^12 +raise_l_cornerlip"
check "forward json" 0 "$PADFACE" forward --pad 0.3,-0.2,0.1 --json
python3 -c "import json,sys; j=json.load(open('$TMP/out')); assert len(j['peps'])==18 and j['faps']" \
  && passed=$((passed + 1)) || { echo "FAIL forward --json is not the expected JSON"; failed=$((failed + 1)); }
check "forward out of box" 2 "$PADFACE" forward --pad 2,0,0
check "forward no input" 2 "$PADFACE" forward
check "forward both inputs" 2 "$PADFACE" forward --pad 0,0,0 --emotion happy
check "forward missing model" 1 "$PADFACE" forward --emotion happy --pad-pep "$TMP/none.json"
expect_err "forward missing model" "none.json"
sed 's/"residual_sd": [0-9.e-]*/"residual_sd": -1/' "$SRC/models/pad_pep.json" >"$TMP/bad.json"
check "forward malformed model" 1 "$PADFACE" forward --emotion happy --pad-pep "$TMP/bad.json"
expect_err "forward malformed model" "bad.json: peps.1.1L.residual_sd: must be positive"

# fit on the synthetic database below writes a model that loads.
check "fit missing rows" 1 "$PADFACE" fit "$TMP/nope.csv" -o "$TMP/x.json"
[ ! -e "$TMP/x.json" ] && passed=$((passed + 1)) || { echo "FAIL fit wrote output on error"; failed=$((failed + 1)); }
check "fit bad order" 2 "$PADFACE" fit "$TMP/nope.csv" --order 3 -o "$TMP/x.json"

# Train and cluster on a synthetic JAFFE-like database (10 subjects x 7
# expressions x 3 images, PEPs from a random quadratic model + noise).
python3 - "$TMP/db.csv" <<'PY'
import random, sys
random.seed(1)
codes = ["1.1L","1.1R","1.2L","1.2R","1.3L","1.3R","2.1L","2.1R","2.2L","2.2R","2.3L","2.3R",
         "3.1","3.2","3.3","3.4","4.1","4.2"]
C = {'AN': (-0.59, 0.08, 0.47), 'DI': (-0.59, -0.01, 0.40), 'FE': (-0.08, 0.18, -0.39),
     'HA': (0.63, 0.40, 0.29), 'NE': (0.03, -0.04, -0.07), 'SA': (-0.28, -0.12, -0.37),
     'SU': (0.41, 0.55, 0.19)}
coef = [[random.uniform(-1, 1) for _ in range(7)] for _ in codes]
out = ["image,subject,expression,P,A,D," + ",".join(codes)]
for s in range(10):
    for e, c in C.items():
        for i in range(3):
            pad = [x + random.gauss(0, 0.1) for x in c]
            peps = [max(-1, min(1, sum(k[j] * pad[j] ** 2 + k[3 + j] * pad[j] for j in range(3))
                                + k[6] + random.gauss(0, 0.05))) for k in coef]
            out.append(f"S{s}.{e}{i},S{s},{e}," + ",".join("%.4f" % x for x in pad + peps))
open(sys.argv[1], "w").write("\n".join(out) + "\n")
PY
check "fit" 0 "$PADFACE" fit "$TMP/db.csv" --order 1 -o "$TMP/fitted.json"
check "fitted model loads" 0 "$PADFACE" forward --emotion sad --pad-pep "$TMP/fitted.json"
check "train" 0 "$PADFACE" train "$TMP/db.csv" -o "$TMP/trained.json" --report "$TMP/report.md"
expect_out "train Table 7" "^\| \*\*Average \(paper's 12\)\*\* \| 0.38 \| 0.84 \| 0.66 \| 0.69 \| 0\.9[0-9]"
expect_out "train order comparison" "second-order model fits better"
grep -q "Test images:" "$TMP/report.md" && passed=$((passed + 1)) || { echo "FAIL train report"; failed=$((failed + 1)); }
check "trained model loads" 0 "$PADFACE" forward --emotion happy --pad-pep "$TMP/trained.json"
grep -q '"category_prior"' "$TMP/trained.json" && passed=$((passed + 1)) || { echo "FAIL trained model has no category prior"; failed=$((failed + 1)); }
# A database table has per-image columns outside the per-frame schema.
check "estimate, category prior" 0 "$PADFACE" estimate --ignore-extra-columns --peps "$TMP/db.csv" --pad-pep "$TMP/trained.json" --prior categories
expect_out "estimate, category prior" "^0,0\.000000,1,-?[0-9]"
check "category prior over time" 0 "$PADFACE" estimate --ignore-extra-columns --peps "$TMP/db.csv" --pad-pep "$TMP/trained.json" --prior categories --temporal
expect_out "category prior over time" "^1,0\.033333,1,-?[0-9]"
check "train is deterministic" 0 "$PADFACE" train "$TMP/db.csv" -o "$TMP/trained2.json"
cmp -s "$TMP/trained.json" "$TMP/trained2.json" && passed=$((passed + 1)) || { echo "FAIL train not deterministic"; failed=$((failed + 1)); }
check "cluster" 0 "$PADFACE" db cluster "$TMP/db.csv"
expect_out "cluster purity" "^purity 0\.[6-9][0-9]+ .*paper's Table 4: 0.615"
expect_out "cluster totals" "^\| Total \| 30 \| 30 \| 30 \| 30 \| 30 \| 30 \| 30 \| 210 \|"
cut -d, -f1,3- "$TMP/db.csv" >"$TMP/nosubject.csv"
check "train without subjects" 1 "$PADFACE" train "$TMP/nosubject.csv" -o "$TMP/x.json"
expect_err "train without subjects" "needs a subject"
check "db needs a subcommand" 2 "$PADFACE" db
check "cameras without devices" 0 "$PADFACE" cameras --dev-root "$TMP/nodev"
expect_out "cameras without devices" "no cameras found"

echo "cli: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
