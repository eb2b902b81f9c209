"""import padface: the module against the padface command on the same inputs."""

import json
import math
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import padface
from conftest import data_path


def run_cli(padface_bin, *args):
    return subprocess.run([padface_bin, *args], check=True, capture_output=True, text=True).stdout


def test_forward_equals_the_command(padface_bin):
    peps, faps = padface.forward("happy")
    cli = json.loads(run_cli(padface_bin, "forward", "--emotion", "happy", "--json"))
    assert list(peps) == padface.pep_codes and len(peps) == 18
    for code, value in cli["peps"].items():
        assert peps[code] == pytest.approx(value, abs=1e-12)
    assert set(faps) == set(range(1, 69))
    for number, value in cli["faps"].items():
        assert faps[int(number)] == pytest.approx(value, abs=1e-9)
    assert sum(1 for v in faps.values() if v != 0.0) == len(cli["faps"])
    # A PAD triple gives what its word gives.
    by_pad, _ = padface.forward(tuple(cli["pad"][k] for k in "PAD"))
    assert by_pad == pytest.approx(peps)


@pytest.mark.parametrize("bad, error", [
    ((2.0, 0.0, 0.0), ValueError), ((float("nan"), 0, 0), ValueError), ((0.1, 0.2), ValueError),
    ("no-such-emotion", padface.Error), (object(), TypeError)])
def test_forward_refuses_bad_pad(bad, error):
    with pytest.raises(error):
        padface.forward(bad)


def test_analyze_video_is_the_csv_of_padface_analyze(padface_bin, tmp_path):
    clip = data_path("videos", "clips", "single_face.mp4")
    df = padface.analyze_video(clip)
    run_cli(padface_bin, "analyze", clip, "-o", str(tmp_path))
    csv = (tmp_path / "single_face.pad.csv").read_text()
    header = csv.splitlines()[0].split(",")
    assert list(df.columns) == header
    assert len(df) == len(csv.splitlines()) - 1 > 10
    assert df["frame"].dtype == np.int64 and df["P"].dtype == np.float64
    assert padface.to_csv_text(df) == csv
    # Full precision, not the CSV's rounding.
    assert (df["P"] - df["P"].round(5)).abs().max() > 0


def test_analyze_video_options_reach_the_pipeline(padface_bin, tmp_path):
    clip = data_path("videos", "crema-d", "1001_DFA_HAP_XX.flv")
    df = padface.analyze_video(clip, prior="categories", temporal=False)
    run_cli(padface_bin, "analyze", clip, "-o", str(tmp_path), "--prior", "categories", "--no-temporal")
    assert padface.to_csv_text(df) == (tmp_path / "1001_DFA_HAP_XX.pad.csv").read_text()
    default = padface.analyze_video(clip)
    assert not np.allclose(default["P"], df["P"])


def test_analyze_video_measured_options_are_the_commands(padface_bin, tmp_path):
    # The options measured and not the default (README, "Unseen faces"):
    # the same keywords as analyze's flags give analyze's CSV.
    clip = data_path("videos", "clips", "single_face.mp4")
    flags = {"neutral_noise_full_covariance": "--neutral-noise-full-covariance",
             "mixture_evidence": "--mixture-evidence", "lips_from_image": "--lips-from-image"}
    df = padface.analyze_video(clip, **{k: True for k in flags})
    run_cli(padface_bin, "analyze", clip, "-o", str(tmp_path), *flags.values())
    assert padface.to_csv_text(df) == (tmp_path / "single_face.pad.csv").read_text()
    assert padface.to_csv_text(df) != padface.to_csv_text(padface.analyze_video(clip))
    # The combinations analyze refuses, by their keywords.
    with pytest.raises(ValueError, match="neutral_noise_full_covariance.*neutral_noise_sd"):
        padface.Analyzer(neutral_noise_full_covariance=True, neutral_noise_sd=0)
    with pytest.raises(ValueError, match="mixture_evidence.*prior='categories'"):
        padface.Analyzer(mixture_evidence=True, prior="neutral")


def test_analyzer_process_on_decoded_frames():
    import cv2

    clip = data_path("videos", "clips", "single_face.mp4")
    cap = cv2.VideoCapture(clip)
    analyzer = padface.Analyzer()
    results = []
    t = 0.0
    while len(results) < 12:
        ok, bgr = cap.read()
        if not ok:
            break
        rgb = bgr[:, :, ::-1]  # a non-contiguous view: the module copies it
        results.append(analyzer.process(rgb, t))
        t += 1 / 25
    assert len(results) == 12
    r = results[-1]
    assert r["ok"] and r["state"] in ("tracking", "reacquired")
    assert r["landmarks"].shape == (68, 2) and np.isfinite(r["landmarks"]).all()
    assert set(r["pose"]) == {"yaw_deg", "pitch_deg", "roll_deg"}
    assert list(r["peps"]) == padface.pep_codes
    assert all(-1 <= v <= 1 for v in r["pad"]) and all(s > 0 for s in r["sigma"])
    assert isinstance(r["nearest_word"], str) and r["nearest_word"]
    # BGR given as BGR is the same frame.
    again = padface.Analyzer()
    cap = cv2.VideoCapture(clip)
    ok, bgr = cap.read()
    a = again.process(bgr, 0.0, bgr=True)
    assert a["peps"] == pytest.approx(results[0]["peps"])


@pytest.mark.parametrize("frame, error", [
    (np.zeros((10, 10), np.uint8), ValueError), (np.zeros((10, 10, 3), np.float32), TypeError),
    (np.zeros((0, 10, 3), np.uint8), ValueError), (np.zeros((10, 10, 4), np.uint8), ValueError)])
def test_analyzer_refuses_bad_frames(frame, error):
    with pytest.raises(error):
        padface.Analyzer().process(frame, 0.0)


def test_analyzer_refuses_time_going_back():
    a = padface.Analyzer()
    a.process(np.zeros((48, 64, 3), np.uint8), 1.0)
    for t in (1.0, 0.5, float("nan"), -1.0):
        with pytest.raises(ValueError):
            a.process(np.zeros((48, 64, 3), np.uint8), t)


def test_bad_input_raises_with_padfaces_message(tmp_path):
    with pytest.raises(padface.Error, match="nonexistent.mp4"):
        padface.analyze_video(str(tmp_path / "nonexistent.mp4"))
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"\x00not a video" * 100)
    with pytest.raises(padface.Error, match="broken.mp4"):
        padface.analyze_video(str(broken))
    with pytest.raises(TypeError, match="unknown option 'tempral'"):
        padface.analyze_video(str(broken), tempral=False)
    with pytest.raises(ValueError, match="prior"):
        padface.Analyzer(prior="cats")
    with pytest.raises(ValueError, match="neutral_noise_sd"):
        padface.Analyzer(neutral_noise_sd=float("inf"))
    with pytest.raises(padface.Error, match="neutral: .*missing.png"):
        padface.Analyzer(neutral=str(tmp_path / "missing.png"))
    with pytest.raises(padface.Error, match="pad_pep.json|no-such"):
        padface.forward("happy", pad_pep=str(tmp_path / "no-such-pad_pep.json"))


def test_analyze_to_csv_refuses_to_write_over_its_input(tmp_path):
    # The CSV is written in place, so a csv_path naming the input (here by a
    # symlink) would truncate the video before reading it.
    clip = tmp_path / "clip.mp4"
    original = open(data_path("videos", "clips", "single_face.mp4"), "rb").read()
    clip.write_bytes(original)
    link = tmp_path / "link.csv"
    link.symlink_to(clip)
    with pytest.raises(padface.Error, match="csv_path .*link.csv: is the input"):
        padface.analyze_to_csv(str(clip), str(link))
    assert clip.read_bytes() == original
    # Nor a neutral image or a model file it is given.
    photo = tmp_path / "me.png"
    photo.write_bytes(b"precious")
    with pytest.raises(padface.Error, match="csv_path .*me.png: is the input"):
        padface.analyze_to_csv(str(clip), str(photo), neutral=str(photo))
    assert photo.read_bytes() == b"precious"
    model = tmp_path / "model.json"
    model.write_bytes(b"{}")
    with pytest.raises(padface.Error, match="is the input"):
        padface.analyze_to_csv(str(clip), str(model), pad_pep=str(model))
    assert model.read_bytes() == b"{}"


def test_analysis_releases_the_gil():
    clip = data_path("videos", "clips", "single_face.mp4")
    done = threading.Event()
    result = {}

    def work():
        result["df"] = padface.analyze_video(clip)
        done.set()

    thread = threading.Thread(target=work)
    ticks = 0
    thread.start()
    start = time.monotonic()
    while not done.is_set():  # pure-Python work: runs only while the C++ side has let go of the GIL
        ticks += 1
        time.sleep(0.001)
    thread.join()
    elapsed = time.monotonic() - start
    assert len(result["df"]) > 10
    assert elapsed > 0.2 and ticks > 30 * elapsed, (ticks, elapsed)


def test_render_pad_and_peps():
    neutral = padface.render()
    happy = padface.render(pad="happy")
    assert neutral.shape == (480, 640, 3) and neutral.dtype == np.uint8
    diff = np.abs(happy.astype(int) - neutral.astype(int))
    assert diff.mean() > 0.5 and diff.max() > 60  # the mouth moved
    peps, _ = padface.forward("happy")
    by_peps = padface.render(peps=peps)
    assert np.abs(by_peps.astype(int) - happy.astype(int)).max() <= 2
    small = padface.render(pad=(0.0, 0.0, 0.0), width=160, height=120, yaw=20)
    assert small.shape == (120, 160, 3)
    # RGB order: the skin is redder than it is blue.
    centre = neutral[200:280, 280:360].reshape(-1, 3).astype(float).mean(0)
    assert centre[0] > centre[2]


@pytest.mark.parametrize("kwargs, error", [
    ({"pad": (0, 0, 0), "peps": {}}, ValueError), ({"peps": {"9.9": 0.1}}, ValueError),
    ({"peps": {"1.1L": math.nan}}, ValueError), ({"width": 5}, ValueError),
    ({"yaw": 400}, ValueError), ({"gain": "mouth=99"}, padface.Error)])
def test_render_refuses_bad_input(kwargs, error):
    with pytest.raises(error):
        padface.render(**kwargs)


def test_render_says_what_peps_must_be():
    with pytest.raises(TypeError, match="'peps' must be a dict .PEP code: value., got list"):
        padface.render(peps=[0.0] * 18)
