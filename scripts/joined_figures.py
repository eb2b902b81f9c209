#!/usr/bin/env python3
"""Figures of the joined CREMA-D clips (scripts/make-joined-clips.sh) from
`padface analyze` outputs, per read.

Usage: joined_figures.py OUT_ROOT PARTS_CSV CONFIG [CONFIG ...]
  OUT_ROOT/CONFIG/<clip>.pad.csv: the per-frame outputs of one read of the
  joined clips; PARTS_CSV: make-joined-clips.sh's parts.csv (the two parts
  of each clip and their frame counts).

Prints, per read, the expressive part's mean PAD over its tracked frames
and its nearest Table 6 category (DESIGN.md section 3) for each clip, then
a summary row per read: expressive parts nearest right (of 10), the mean
distance of their means to their category's PAD, and the NEU parts' mean P
and mean distance to NEU. Standard library only.
"""
import csv
import math
import sys

TABLE6 = {  # DESIGN.md section 3 (the paper's Table 6)
    "ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEA": (-0.08, 0.18, -0.39),
    "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
    "SUR": (0.41, 0.55, 0.19),
}


def nearest(p):
    return min(TABLE6, key=lambda c: math.dist(p, TABLE6[c]))


def part_mean(path, first, count):
    """Mean PAD over the tracked rows with frame index in [first, first + count)."""
    pads = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            i = int(r["frame"])
            if first <= i < first + count and r["P"] != "" and r["state"] != "lost":
                pads.append(tuple(float(r[k]) for k in "PAD"))
    if not pads:
        return None
    return tuple(sum(p[k] for p in pads) / len(pads) for k in range(3))


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    root, parts_csv, configs = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(parts_csv, newline="") as f:
        parts = list(csv.DictReader(f))
    table = {}
    for cfg in configs:
        for p in parts:
            n1 = int(p["first_frames"])
            n2 = int(p["second_frames"])
            path = f"{root}/{cfg}/{p['clip']}.pad.csv"
            table[cfg, p["clip"], "first"] = (p["first_part"], part_mean(path, 0, n1))
            table[cfg, p["clip"], "second"] = (p["second_part"], part_mean(path, n1, n2))
    print("## Joined CREMA-D clips: the expressive part's mean PAD (nearest)\n")
    print("| read | " + " | ".join(p["clip"] for p in parts) + " |")
    print("|---|" + "---|" * len(parts))
    summary = []
    for cfg in configs:
        cells, right, dist, neu_p, neu_d = [], 0, [], [], []
        for p in parts:
            for which in ("first", "second"):
                label, m = table[cfg, p["clip"], which]
                if m is None:
                    if label != "NEU":
                        cells.append("no face")
                    continue
                if label == "NEU":
                    neu_p.append(m[0])
                    neu_d.append(math.dist(m, TABLE6["NEU"]))
                    continue
                right += nearest(m) == label
                dist.append(math.dist(m, TABLE6[label]))
                cells.append(f"{m[0]:+.2f} {m[1]:+.2f} {m[2]:+.2f} ({nearest(m)})")
        print(f"| {cfg} | " + " | ".join(cells) + " |")
        summary.append((cfg, right, len(dist), sum(dist) / max(1, len(dist)),
                        sum(neu_p) / max(1, len(neu_p)), sum(neu_d) / max(1, len(neu_d))))
    print("\n| read | expressive parts nearest right | their mean distance from the category | "
          "NEU parts mean P | NEU parts distance from NEU |")
    print("|---|---|---|---|---|")
    for cfg, right, n, d, p, nd in summary:
        print(f"| {cfg} | {right} / {n} | {d:.3f} | {p:+.3f} | {nd:.3f} |")
    print()


if __name__ == "__main__":
    main()
