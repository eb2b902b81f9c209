"""Tests of scripts/eval_cnn_table.py, the table of scripts/eval-cnn.sh: how a
CNN's verdict line becomes category probabilities, its probability-weighted
and argmax PAD, the correlation, the 0.2 s sampling of padface's rows, and
the script's refusal of bad input.
Usage: eval_cnn_table_test.py REPO_ROOT"""
import math, os, subprocess, sys, tempfile

root = sys.argv[1]
sys.path.insert(0, os.path.join(root, "scripts"))
import eval_cnn_table as t

failures = []
def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)

with tempfile.TemporaryDirectory() as d:
    # Verdict lines as classify.js / classify-faceapi.js print them.
    tsv = os.path.join(d, "v.tsv")
    with open(tsv, "w") as f:
        f.write(f"{d}/png/a/x.png\thappy\t0.60\thappy=0.60,neutral=0.30,sad=0.10,angry=0.00,disgust=0.00,fear=0.00,surprise=0.00\n")
        f.write(f"{d}/png/a/y.png\tnoface\n")
    v = t.cnn(tsv, d)
    check(sorted(v) == ["png/a/x.png", "png/a/y.png"], f"keys relative to the output dir: {sorted(v)}")
    check(v["png/a/y.png"] is None, "a noface line reads as no face")
    x = v["png/a/x.png"]
    check(abs(x["HAP"] - 0.6) < 1e-12 and abs(x["NEU"] - 0.3) < 1e-12 and abs(x["SAD"] - 0.1) < 1e-12,
          f"labels mapped to the categories: {x}")
    check(t.argmax(x) == "HAP", "argmax")
    # The weighted PAD is the probability-weighted sum of the category PADs.
    w = t.weighted(x)
    for i in range(3):
        want = 0.6 * t.CAT["HAP"][i] + 0.3 * t.CAT["NEU"][i] + 0.1 * t.CAT["SAD"][i]
        check(abs(w[i] - want) < 1e-12, f"weighted PAD[{i}] {w[i]} vs {want}")
    one_hot = {c: (1.0 if c == "SUR" else 0.0) for c in t.CAT}
    check(t.weighted(one_hot) == tuple(t.CAT["SUR"]), "a certain verdict's PAD is its category's")
    check(all(t.nearest(t.CAT[c]) == c for c in t.CAT), "each category PAD is nearest its own category")
    check(t.nearest((0.6, 0.4, 0.3), ("HAP", "NEU")) == "HAP", "nearest among a subset")

    # A line that is not a verdict, or lacks a category, is refused clearly.
    for bad in ["x.png\thappy\n", "x.png\thappy\t0.5\thappy=0.5,neutral=0.5\n",
                "x.png\thappy\t0.5\tcontempt=0.5,neutral=0.5\n"]:
        p = os.path.join(d, "bad.tsv")
        open(p, "w").write(bad)
        r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {os.path.join(root, 'scripts')!r}); "
                            f"import eval_cnn_table as t; t.cnn({p!r}, {d!r})"], capture_output=True, text=True)
        check(r.returncode != 0 and "eval_cnn_table:" in r.stderr, f"bad line {bad!r} refused: rc {r.returncode}, {r.stderr!r}")

    # Correlation: Pearson's r; NaN where it is undefined.
    check(abs(t.corr([1, 2, 3], [2, 4, 6]) - 1) < 1e-12, "r = 1 on a line")
    check(abs(t.corr([1, 2, 3], [3, 2, 1]) + 1) < 1e-12, "r = -1 on a falling line")
    check(math.isnan(t.corr([1, 1, 1], [1, 2, 3])), "r of a constant is NaN")
    check(math.isnan(t.corr([1], [2])), "r of one value is NaN")

    # The rows nearest 0, 0.2, 0.4 s of a 30 fps clip, none twice.
    rows = [{"timestamp": f"{k / 30:.6f}", "P": "0"} for k in range(31)]
    got = [float(r["timestamp"]) for r in t.at_times(rows)]
    check(len(got) == 6 and all(abs(g - k * 0.2) < 1 / 60 + 1e-9 for k, g in enumerate(got)),
          f"0.2 s sampling: {got}")
    check(t.at_times([{"P": "0"}]) == [{"P": "0"}], "rows without timestamps are kept as they are")

    # The script refuses a data root without the sets, naming what is missing.
    r = subprocess.run([os.path.join(root, "scripts", "eval-cnn.sh"), os.path.join(d, "nothing")],
                       capture_output=True, text=True)
    check(r.returncode == 1 and "missing" in r.stderr, f"eval-cnn.sh on an empty root: rc {r.returncode}, {r.stderr!r}")

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
