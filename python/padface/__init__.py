"""padface: emotion (Pleasure-Arousal-Dominance) from faces, and emotion on an avatar's face.

The C++ pipeline of the `padface` command, from Python:

    import padface
    df = padface.analyze_video("clip.mp4")            # pandas.DataFrame, one row per frame
    an = padface.Analyzer(prior="categories")          # your own frames (RGB uint8 arrays)
    r = an.process(frame, t=0.04)                      # dict: landmarks, pose, PEPs, PAD, sigmas
    peps, faps = padface.forward("happy")              # PAD -> PEPs -> MPEG-4 FAPs
    img = padface.render(pad=(0.55, 0.24, 0.28))       # the avatar, uint8 RGB (480, 640, 3)

The DataFrame's columns are the per-frame CSV schema of `padface analyze`
(README, "The per-frame columns"): the same rows at full precision.
Errors that padface reports raise padface.Error with padface's message.
"""

from ._padface import Analyzer, Error, expand_inputs, forward, pep_codes, render  # noqa: F401
from . import _padface

__all__ = ["Analyzer", "Error", "analyze_video", "expand_inputs", "forward", "render", "pep_codes",
           "OPENFACE_COLUMNS"]

# Our per-frame columns and their OpenFace equivalents (OpenFace's CSV:
# frame, timestamp, confidence, success, pose_Rx/Ry/Rz in radians).
OPENFACE_COLUMNS = {
    "frame": "frame",
    "timestamp": "timestamp",
    "confidence": "confidence",
    "state": "success (state != 'lost')",
    "pitch_deg": "pose_Rx (radians = degrees * pi / 180)",
    "yaw_deg": "pose_Ry (radians)",
    "roll_deg": "pose_Rz (radians)",
}


def analyze_video(path, **options):
    """Every frame of a video file, an image or an image folder through the pipeline.

    Returns a pandas.DataFrame with exactly the columns of `padface analyze`'s
    per-frame CSV (frame, timestamp, state, confidence, yaw_deg, pitch_deg,
    roll_deg, the 18 PEPs, conf_<PEP>, P, A, D, sigma_P/A/D, residual,
    nearest_word, neutral_mode), values at full precision (NaN where the CSV
    has an empty cell). Keywords: as Analyzer, plus two_pass (True, the
    default as in `padface analyze`: the two-pass read of a video file;
    False: `--one-pass`; 'posterior': `--clip-posterior`) and sequence=True
    for `--sequence`.
    """
    import pandas as pd

    columns, order, _ = _padface._analyze_video_columns(str(path), **options)
    df = pd.DataFrame({name: columns[name] for name in order}, columns=order)
    df["frame"] = df["frame"].astype("int64")
    return df


def analyze_to_csv(path, csv_path, **options):
    """Writes `padface analyze`'s per-frame CSV of one input to csv_path (byte for byte).

    Returns {frames, tracked, mean_pad}. Used by padface.dask; csv_path is
    written in place (pass a temporary name and rename it when complete).
    """
    return _padface._analyze_to_csv(str(path), str(csv_path), **options)


# The CSV's per-column number formats (core/frame_columns.h, PadCsvRow), for
# writing a DataFrame back as padface's CSV.
def _csv_format(name):
    if name == "frame":
        return "{:d}"
    if name == "timestamp":
        return "{:.6f}"
    if name in ("confidence", "residual") or name.startswith("conf_"):
        return "{:.4f}"
    if name.endswith("_deg"):
        return "{:.2f}"
    return "{:.5f}"


# Columns the CSV leaves empty when there is no value (no pose; no residual).
_EMPTY_WHEN_NAN = {"yaw_deg", "pitch_deg", "roll_deg", "residual"}


def to_csv_text(df):
    """The DataFrame as padface's per-frame CSV text (what `padface analyze` writes)."""
    import math

    text_columns = {"state", "nearest_word", "neutral_mode"}
    formats = {c: (None if c in text_columns else _csv_format(c)) for c in df.columns}
    lines = [",".join(df.columns)]
    for row in df.itertuples(index=False):
        cells = []
        for c, v in zip(df.columns, row):
            f = formats[c]
            if f is None:
                cells.append(str(v))
            elif c in _EMPTY_WHEN_NAN and isinstance(v, float) and math.isnan(v):
                cells.append("")
            else:
                cells.append(f.format(int(v) if c == "frame" else v))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"
