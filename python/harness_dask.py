"""Runs the shards of a Monte Carlo scenario on a Dask cluster, then merges them.

    python python/harness_dask.py SCENARIO --shards N --out DIR \\
        [--scheduler tcp://HOST:8786 | --workers W] [--harness PATH] [--fmus DIR] \\
        [--work DIR] [--threads T]

Each shard K/N is one Dask task: on its worker it runs
`harness run SCENARIO --shard K/N --out WORK/shard_K_of_N --threads T` as a
subprocess. When every shard has finished, `harness merge --out DIR` of the shard
folders runs here, so DIR holds the same bytes as one unsharded `harness run`.

The harness binary, the scenario, its FMUs and WORK (default DIR/shards) must be
at the same paths on every worker and on this machine: a shared filesystem, as on
an HPC cluster. Without --scheduler a Dask LocalCluster of W worker processes
(one thread each) runs on this machine.

A shard that fails is named with its exit status and the end of its stderr, and
nothing is merged; the shards that finished keep their folders, so does Ctrl-C.
The same module is importable (`run_shards`) with a `distributed.Client`.
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_HARNESS = Path(os.environ.get("HARNESS", ROOT / "target" / "release" / "harness"))


class ShardFailed(RuntimeError):
    """One or more shards did not finish; the message names each."""


def run_shard(harness, scenario, shard, count, folder, fmus=None, threads=1):
    """One shard on a worker: `harness run --shard`; its outcome as a dict."""
    cmd = [str(harness), "run", str(scenario), "--shard", f"{shard}/{count}", "--out", str(folder)]
    if fmus is not None:
        cmd += ["--fmus", str(fmus)]
    if threads is not None:
        cmd += ["--threads", str(threads)]
    clock = time.monotonic()
    out = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "HARNESS_PROGRESS": "off"})
    return {
        "shard": f"{shard}/{count}",
        "folder": str(folder),
        "returncode": out.returncode,
        "stderr": out.stderr[-2000:],
        "seconds": time.monotonic() - clock,
        "host": os.uname().nodename,
    }


def run_shards(client, harness, scenario, shards, out, fmus=None, work=None, threads=1, log=print):
    """Submits the `shards` shards of `scenario` to the Dask `client`, waits for them,
    merges their folders into `out`. Returns timings; raises ShardFailed naming every
    failed shard."""
    import cloudpickle
    from distributed import as_completed

    if __name__ != "__main__":
        # Workers need not import this file: the task travels by value.
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    harness, scenario, out = Path(harness).resolve(), Path(scenario).resolve(), Path(out).resolve()
    work = Path(work).resolve() if work is not None else out / "shards"
    fmus = Path(fmus).resolve() if fmus is not None else None
    folders = [work / f"shard_{k}_of_{shards}" for k in range(1, shards + 1)]
    clock = time.monotonic()
    futures = [
        client.submit(run_shard, harness, scenario, k, shards, folder, fmus, threads, pure=False)
        for k, folder in zip(range(1, shards + 1), folders)
    ]
    failed = []
    try:
        for future in as_completed(futures):
            r = future.result()
            if r["returncode"] == 0:
                log(f"shard {r['shard']} finished in {r['seconds']:.2f} s on {r['host']}")
            else:
                failed.append(r)
                log(f"shard {r['shard']} failed (exit status {r['returncode']})")
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
    shard_seconds = time.monotonic() - clock
    if failed:
        raise ShardFailed(
            "\n".join(
                f"shard {r['shard']} ({r['folder']}) failed with exit status {r['returncode']}: {r['stderr'].strip()}"
                for r in sorted(failed, key=lambda r: int(r["shard"].split("/")[0]))
            )
        )
    merge = subprocess.run(
        [str(harness), "merge", "--out", str(out), *map(str, folders)], capture_output=True, text=True
    )
    if merge.returncode != 0:
        raise ShardFailed(f"harness merge failed: {merge.stderr.strip()}")
    total = time.monotonic() - clock
    log(f"merged {shards} shard(s) into {out} in {total:.2f} s (shards {shard_seconds:.2f} s, merge {total - shard_seconds:.2f} s)")
    return {"shards_seconds": shard_seconds, "total_seconds": total, "folders": [str(f) for f in folders]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", help="Monte Carlo scenario file")
    p.add_argument("--shards", type=int, required=True, help="number of shards N (Dask tasks)")
    p.add_argument("--out", required=True, help="folder of the merged outputs")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster here)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster worker processes")
    p.add_argument("--harness", default=DEFAULT_HARNESS, help=f"the harness binary (default {DEFAULT_HARNESS})")
    p.add_argument("--fmus", help="as `harness run --fmus`")
    p.add_argument("--work", help="folder of the shard folders (default OUT/shards)")
    p.add_argument("--threads", type=int, default=1, help="threads of each shard's harness (default 1)")
    a = p.parse_args(argv)
    if a.shards < 1:
        p.error("--shards must be at least 1")
    from distributed import Client, LocalCluster

    if a.scheduler:
        client, cluster = Client(a.scheduler), None
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
    try:
        run_shards(client, a.harness, a.scenario, a.shards, a.out, a.fmus, a.work, a.threads)
    except ShardFailed as e:
        print(f"harness_dask: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("harness_dask: interrupted; the finished shards keep their folders", file=sys.stderr)
        return 130
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
