#!/usr/bin/env python3
"""Figures of the PAD priors on video, from `padface analyze` outputs.

Usage: temporal_figures.py OUT_ROOT TRACK_CSV CONFIG [CONFIG ...]
  OUT_ROOT/CONFIG/<clip>.pad.csv are the per-frame outputs of one prior
  setting (scripts/temporal-figures.sh writes them); TRACK_CSV is the PAD
  track drawn on the bundled avatar recording (time,P,A,D, linear between
  rows).

Prints, per setting:
  - jitter: the median over frames and P, A, D of |x[t+1] - 2 x[t] + x[t-1]|
    (second difference of consecutive tracked frames), per clip and pooled
    (all clips' second differences together);
  - avatar_pad_track: Pearson correlation of P, A, D with the drawn track,
    and the RMS error;
  - CREMA-D: per clip the mean PAD over the tracked frames, its nearest
    Table 6 category (DESIGN.md section 3), how many of the 6 are right,
    and the mean distance of the clip means to their category's PAD;
  - the share of labels inside +-2 sigma on the avatar track.
Standard library only.
"""
import csv
import math
import os
import statistics
import sys

TABLE6 = {  # DESIGN.md section 3 (the paper's Table 6)
    "ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEA": (-0.08, 0.18, -0.39),
    "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
    "SUR": (0.41, 0.55, 0.19),
}


def read_rows(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["P"] == "" or r["state"] == "lost" or r["residual"] == "":
                rows.append(None)  # no face measured: breaks a run
                continue
            rows.append({
                "t": float(r["timestamp"]),
                "pad": tuple(float(r[k]) for k in ("P", "A", "D")),
                "sigma": tuple(float(r[k]) for k in ("sigma_P", "sigma_A", "sigma_D")),
            })
    return rows


def second_differences(rows):
    out = []
    for i in range(2, len(rows)):
        a, b, c = rows[i - 2], rows[i - 1], rows[i]
        if a is None or b is None or c is None:
            continue
        out.extend(abs(c["pad"][k] - 2 * b["pad"][k] + a["pad"][k]) for k in range(3))
    return out


def pearson(x, y):
    mx, my = statistics.fmean(x), statistics.fmean(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def track_at(track, t):
    if t <= track[0][0]:
        return track[0][1]
    for (t0, p0), (t1, p1) in zip(track, track[1:]):
        if t0 <= t <= t1:
            w = (t - t0) / (t1 - t0)
            return tuple(p0[k] + w * (p1[k] - p0[k]) for k in range(3))
    return track[-1][1]


def nearest(pad):
    return min(TABLE6, key=lambda c: math.dist(pad, TABLE6[c]))


def main():
    root, track_csv, configs = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(track_csv, newline="") as f:
        track = [(float(r["time"]), (float(r["P"]), float(r["A"]), float(r["D"])))
                 for r in csv.DictReader(f)]
    for cfg in configs:
        d = os.path.join(root, cfg)
        clips = sorted(n[: -len(".pad.csv")] for n in os.listdir(d) if n.endswith(".pad.csv"))
        print(f"== {cfg}")
        pooled = []
        crema_right, crema_dist, crema_n = 0, [], 0
        for clip in clips:
            rows = read_rows(os.path.join(d, clip + ".pad.csv"))
            sd = second_differences(rows)
            pooled.extend(sd)
            tracked = [r for r in rows if r is not None]
            line = f"  {clip:26s} frames {len(rows):4d}  jitter {statistics.median(sd):.4f}"
            if clip == "avatar_pad_track":
                truth = [track_at(track, r["t"]) for r in tracked]
                corr = [pearson([r["pad"][k] for r in tracked], [t[k] for t in truth])
                        for k in range(3)]
                rms = math.sqrt(statistics.fmean(
                    (r["pad"][k] - t[k]) ** 2 for r, t in zip(tracked, truth) for k in range(3)))
                in2 = statistics.fmean(
                    abs(r["pad"][k] - t[k]) <= 2 * r["sigma"][k]
                    for r, t in zip(tracked, truth) for k in range(3))
                line += (f"  vs drawn track: r P {corr[0]:.2f} A {corr[1]:.2f} D {corr[2]:.2f}, "
                         f"RMS {rms:.3f}, inside 2 sigma {100 * in2:.0f}%")
            label = next((c for c in TABLE6 if f"_{c}_" in clip), None)
            if label is not None:
                mean = tuple(statistics.fmean(r["pad"][k] for r in tracked) for k in range(3))
                got = nearest(mean)
                crema_n += 1
                crema_right += got == label
                crema_dist.append(math.dist(mean, TABLE6[label]))
                line += (f"  mean ({mean[0]:+.2f}, {mean[1]:+.2f}, {mean[2]:+.2f}) nearest {got}"
                         f"{' (right)' if got == label else ''}")
            print(line)
        print(f"  pooled jitter (median |second difference|, {len(pooled)} values): "
              f"{statistics.median(pooled):.4f}")
        if crema_n:
            print(f"  CREMA-D: nearest category right {crema_right}/{crema_n}; mean distance of "
                  f"the clip means to their category {statistics.fmean(crema_dist):.3f}")


if __name__ == "__main__":
    main()
