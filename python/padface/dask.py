"""Batch analysis on a Dask cluster: one task per input, resumable, failures reported.

    from distributed import Client
    import padface.dask
    client = Client("tcp://scheduler:8786")          # or None: a LocalCluster on this machine
    summary = padface.dask.analyze_many(["videos/"], client=client, out_dir="out/")

Each input becomes out_dir/<stem>.pad.csv, byte for byte what `padface analyze
INPUT -o out_dir` writes, plus out_dir/<stem>.pad.json (what was run on what:
the input's size and modification time, the options, the counts). A re-run
skips an input whose record matches (resume); force=True redoes it. A file
that fails is a row with status "failed" and its error in the summary; the
others go on. A worker that dies mid-task is replaced by Dask and its task
re-run elsewhere (the CSV is written under a temporary name and renamed into
place only when complete, so no half file is ever taken for a result).
The summary (one row per input) is returned as a DataFrame and written to
out_dir/summary.csv.

The workers need padface importable (the same build on every machine, or
PYTHONPATH pointing at it) and read the inputs by the paths given, so use
paths every worker sees (a shared file system).
"""

import json
import os
import socket
import time


def expand_inputs(paths):
    """Folders expand to their video files (sorted), exactly as `padface analyze` does."""
    import padface

    paths = [paths] if isinstance(paths, (str, os.PathLike)) else paths
    return padface.expand_inputs([os.fspath(p) for p in paths])


def _stem(path):
    return os.path.splitext(os.path.basename(os.path.normpath(path)))[0]


def _input_identity(path):
    st = os.stat(path)
    return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _options_key(options):
    return json.dumps(options, sort_keys=True, default=str)


def _write_atomic(path, text):
    tmp = f"{path}.part-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _finished(path, out_dir, options):
    """The record of a finished run of this input with these options, or None."""
    stem = _stem(path)
    record_path = os.path.join(out_dir, stem + ".pad.json")
    csv_path = os.path.join(out_dir, stem + ".pad.csv")
    try:
        with open(record_path, encoding="utf-8") as f:
            record = json.load(f)
        if not os.path.isfile(csv_path) or os.path.getsize(csv_path) != record.get("csv_bytes"):
            return None
        if record.get("input") != os.path.abspath(path) or record.get("options") != _options_key(options):
            return None
        if record.get("identity") != _input_identity(path):
            return None
        return record
    except (OSError, ValueError):
        return None


def analyze_one(path, out_dir, options):
    """One input (a Dask task; also usable alone): the CSV and its record. Never raises for a bad file."""
    import padface

    stem = _stem(path)
    csv_path = os.path.join(out_dir, stem + ".pad.csv")
    row = {"input": path, "csv": csv_path, "status": "failed", "frames": 0, "tracked": 0,
           "P": float("nan"), "A": float("nan"), "D": float("nan"), "seconds": 0.0,
           "worker": f"{socket.gethostname()}:{os.getpid()}", "error": ""}
    start = time.monotonic()
    tmp = f"{csv_path}.part-{os.getpid()}"
    try:
        identity = _input_identity(path) if os.path.isfile(path) else None
        stats = padface.analyze_to_csv(path, tmp, **options)
        os.replace(tmp, csv_path)
        row.update(status="done", frames=stats["frames"], tracked=stats["tracked"])
        row["P"], row["A"], row["D"] = stats["mean_pad"]
        record = {"input": os.path.abspath(path), "identity": identity,
                  "options": _options_key(options), "csv_bytes": os.path.getsize(csv_path),
                  "frames": stats["frames"], "tracked": stats["tracked"],
                  "mean_pad": list(stats["mean_pad"])}
        if identity is not None:
            _write_atomic(os.path.join(out_dir, stem + ".pad.json"), json.dumps(record, indent=1) + "\n")
    except (padface.Error, OSError, ValueError, TypeError) as e:
        row["error"] = str(e)
        try:
            os.remove(tmp)
        except OSError:
            pass
    row["seconds"] = time.monotonic() - start
    return row


def analyze_many(paths, client=None, out_dir=".", force=False, progress=True, retries=1, **options):
    """Analyses every input on a Dask cluster; returns the summary DataFrame.

    paths: files and folders (folders expand to their videos). client: a
    distributed.Client; None starts a LocalCluster of one single-threaded
    worker process per core on this machine, and closes it at the end.
    options: the keywords of padface.analyze_video (neutral, prior, two_pass, ...).
    progress: Dask's console progress bar (the cluster's dashboard shows the
    tasks too, at client.dashboard_link, when bokeh is installed).
    """
    import pandas as pd
    from distributed import Client, LocalCluster
    from distributed import progress as dask_progress

    import padface

    padface.Analyzer(**{k: v for k, v in options.items() if k != "two_pass"})  # bad options fail here, once
    inputs = expand_inputs(paths)
    stems = {}
    for p in inputs:
        if _stem(p) in stems:
            raise ValueError(f"two inputs would write {_stem(p)}.pad.csv: {stems[_stem(p)]} and {p}")
        stems[_stem(p)] = p
    os.makedirs(out_dir, exist_ok=True)

    rows, todo = {}, []
    for p in inputs:
        record = None if force else _finished(p, out_dir, options)
        if record is not None:
            rows[p] = {"input": p, "csv": os.path.join(out_dir, _stem(p) + ".pad.csv"),
                       "status": "skipped", "frames": record["frames"], "tracked": record["tracked"],
                       "P": record["mean_pad"][0], "A": record["mean_pad"][1], "D": record["mean_pad"][2],
                       "seconds": 0.0, "worker": "", "error": ""}
        else:
            todo.append(p)

    own_cluster = None
    if todo and client is None:
        own_cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1,
                                   processes=True, dashboard_address=None)
        client = Client(own_cluster)
    try:
        if todo:
            futures = [client.submit(analyze_one, p, out_dir, options, pure=False, retries=retries,
                                     key=f"padface-analyze-{_stem(p)}-{time.time_ns()}")
                       for p in todo]
            if progress:
                dask_progress(futures)
            for p, f in zip(todo, futures):
                try:
                    rows[p] = f.result()
                except Exception as e:  # the task itself died (e.g. its worker, past the retries)
                    rows[p] = {"input": p, "csv": "", "status": "failed", "frames": 0, "tracked": 0,
                               "P": float("nan"), "A": float("nan"), "D": float("nan"),
                               "seconds": 0.0, "worker": "", "error": f"{type(e).__name__}: {e}"}
    finally:
        if own_cluster is not None:
            client.close()
            own_cluster.close()

    # A worker killed mid-task leaves its temporary files behind: once the
    # input is done (elsewhere), they are garbage.
    import glob

    for p in inputs:
        if rows[p]["status"] in ("done", "skipped"):
            for part in glob.glob(glob.escape(os.path.join(out_dir, _stem(p))) + ".pad.*.part-*"):
                try:
                    os.remove(part)
                except OSError:
                    pass

    summary = pd.DataFrame([rows[p] for p in inputs],
                           columns=["input", "csv", "status", "frames", "tracked", "P", "A", "D",
                                    "seconds", "worker", "error"])
    _write_atomic(os.path.join(out_dir, "summary.csv"), summary.to_csv(index=False))
    return summary
