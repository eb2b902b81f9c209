"""The six CREMA-D clips through padface.dask on a LocalCluster of 1 and of 2
worker processes (one thread each), in one run; prints wall times and the
speed-up. Usage: PYTHONPATH=build/python python3 scripts/bench_dask.py [DATA_ROOT]"""

import os
import sys
import tempfile
import time

from distributed import Client, LocalCluster

import padface.dask


def _warm():
    import padface

    padface.Analyzer()


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("PADFACE_DATA", "../shared/data")
    folder = os.path.join(root, "videos", "crema-d")
    clips = padface.dask.expand_inputs([folder])
    if len(clips) != 6:
        sys.exit(f"bench_dask: expected the six CREMA-D clips in {folder}, found {len(clips)}")

    times = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            # Warm each worker (imports, the shape model's cache) outside the timing.
            client.run(_warm)
            with tempfile.TemporaryDirectory() as out:
                start = time.monotonic()
                summary = padface.dask.analyze_many(clips, client=client, out_dir=out, progress=False)
                times[workers] = time.monotonic() - start
                frames = int(summary["frames"].sum())
                assert (summary["status"] == "done").all(), summary
        print(f"padface.dask, {workers} worker process(es): {times[workers]:.1f} s for {len(clips)} clips, "
              f"{frames} frames, {frames / times[workers]:.1f} frames/s")
    print(f"speed-up with 2 workers on {os.cpu_count()} cores: {times[1] / times[2]:.2f}x")


if __name__ == "__main__":  # the workers are spawned processes: they re-import this file
    main()
