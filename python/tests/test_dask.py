"""padface.dask on a real distributed.LocalCluster: two worker processes on this machine."""

import glob
import os
import signal
import subprocess
import threading
import time

import pytest

distributed = pytest.importorskip("distributed")

import padface.dask  # noqa: E402


@pytest.fixture(scope="module")
def cli_outputs(padface_bin, crema_clips, tmp_path_factory):
    """The six clips through `padface analyze` in one process: the reference."""
    out = tmp_path_factory.mktemp("cli")
    subprocess.run([padface_bin, "analyze", *crema_clips, "-o", str(out), "-j", "1"], check=True,
                   capture_output=True)
    return out


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as c:
        yield c


def kill_first_worker_that_writes(out_dir, stop):
    """Waits for a worker's temporary CSV, then SIGKILLs that worker (its pid is in the name)."""
    while not stop.is_set():
        for part in glob.glob(os.path.join(out_dir, "*.pad.csv.part-*")):
            if os.path.getsize(part) > 0:  # the header is out: the task is mid-run
                pid = int(part.rsplit("-", 1)[1])
                os.kill(pid, signal.SIGKILL)
                return pid
        time.sleep(0.01)
    return None


def test_cluster_outputs_equal_one_process_even_when_a_worker_is_killed(client, crema_clips,
                                                                        cli_outputs, tmp_path):
    out = str(tmp_path / "dask")
    os.makedirs(out)
    stop = threading.Event()
    killed = {}
    killer = threading.Thread(target=lambda: killed.update(pid=kill_first_worker_that_writes(out, stop)))
    killer.start()
    try:
        summary = padface.dask.analyze_many(crema_clips, client=client, out_dir=out, progress=False)
    finally:
        stop.set()
        killer.join()
    assert killed.get("pid"), "no worker was killed mid-task"
    assert list(summary["status"]) == ["done"] * 6, summary[["input", "status", "error"]]
    for clip in crema_clips:
        stem = os.path.splitext(os.path.basename(clip))[0]
        ours = open(os.path.join(out, stem + ".pad.csv"), "rb").read()
        theirs = open(os.path.join(str(cli_outputs), stem + ".pad.csv"), "rb").read()
        assert ours == theirs, stem
    assert not glob.glob(os.path.join(out, "*.part-*"))
    assert os.path.isfile(os.path.join(out, "summary.csv"))
    # The killed worker's task ran again elsewhere; the summary names the workers.
    assert summary["worker"].nunique() >= 2
    assert (summary["frames"] > 0).all() and (summary["tracked"] > 0).all()


def test_resume_skips_finished_inputs_and_a_bad_file_does_not_stop_the_rest(client, crema_clips, tmp_path):
    out = str(tmp_path / "dask")
    first = padface.dask.analyze_many(crema_clips[:2], client=client, out_dir=out, progress=False)
    assert list(first["status"]) == ["done", "done"]
    mtimes = {p: os.stat(p).st_mtime_ns for p in first["csv"]}
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"\x00not a video" * 100)
    second = padface.dask.analyze_many([*crema_clips[:3], str(broken)], client=client, out_dir=out,
                                       progress=False)
    assert list(second["status"]) == ["skipped", "skipped", "done", "failed"]
    assert "broken.mp4" in second["error"].iloc[3]
    assert {p: os.stat(p).st_mtime_ns for p in first["csv"]} == mtimes
    # Other options: not the finished result of those, so redone.
    third = padface.dask.analyze_many(crema_clips[:1], client=client, out_dir=out, progress=False,
                                      temporal=False)
    assert list(third["status"]) == ["done"]
    with pytest.raises(TypeError, match="unknown option"):
        padface.dask.analyze_many(crema_clips[:1], client=client, out_dir=out, progress=False,
                                  tempral=False)
