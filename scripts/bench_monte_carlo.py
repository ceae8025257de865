"""Figures of the Monte Carlo runner at scale, printed as a table:

- the closed-loop study (scenarios/fixed_scheduling_mc.toml, RUNS runs of 10 s)
  whole, as SHARDS shards run one after the other and merged (the shard overhead,
  same total work), and as SHARDS shards on a Dask LocalCluster of 2 worker
  processes (the cluster path's overhead); both merges must give the unsharded
  bytes;
- the peak memory (maximum resident set) of MEMORY_RUNS runs of a short scenario
  (the same loop stopped at 0.5 s, fault at 0.25 s).

    target/venv/bin/python scripts/bench_monte_carlo.py [--runs 10000] [--shards 4]
        [--memory-runs 100000] [--harness target/release/harness] [--work DIR]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
import harness_dask  # noqa: E402

OUTPUTS = ["runs.csv", "summary.json", "envelope_y.csv", "envelope_y.svg"]


def timed(cmd):
    """Runs `cmd`; its wall seconds and peak resident set (MB)."""
    clock = time.monotonic()
    child = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.DEVNULL, env={**os.environ, "HARNESS_PROGRESS": "off"})
    _, status, usage = os.wait4(child.pid, 0)
    if status != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed: status {status}")
    return time.monotonic() - clock, usage.ru_maxrss / 1024


def same(a, b):
    return all((a / f).read_bytes() == (b / f).read_bytes() for f in OUTPUTS)


def scenario(work, runs, short=False):
    text = (ROOT / "scenarios" / "fixed_scheduling_mc.toml").read_text()
    text = text.replace("runs = 200", f"runs = {runs}").replace("../target/fmu", str(ROOT / "target" / "fmu"))
    if short:
        for old, new in [
            ("stop = 10.0", "stop = 0.5"),
            ("fault_start = 5.0", "fault_start = 0.25"),
            ("fault_end = 6.0", "fault_end = 0.5"),
            ("disturbance_time = 0.5", "disturbance_time = 0.05"),
            ("from = 5.0", "from = 0.25"),
            ("after = 5.0", "after = 0.25"),
        ]:
            assert old in text, old
            text = text.replace(old, new)
    path = work / (f"short_{runs}.toml" if short else f"mc_{runs}.toml")
    path.write_text(text)
    return path


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10000)
    p.add_argument("--shards", type=int, default=4)
    p.add_argument("--memory-runs", type=int, default=100000)
    p.add_argument("--harness", default=harness_dask.DEFAULT_HARNESS)
    p.add_argument("--work", help="folder for the outputs (default: a temporary one)")
    a = p.parse_args()
    work = Path(a.work or tempfile.mkdtemp(prefix="mc-bench-")).resolve()
    work.mkdir(parents=True, exist_ok=True)
    h, n, cores = Path(a.harness).resolve(), a.shards, os.cpu_count()
    rows = []

    mc = scenario(work, a.runs)
    whole_s, whole_mb = timed([h, "run", mc, "--out", work / "whole"])
    rows.append((f"{a.runs} runs, whole, {cores} threads", whole_s, whole_mb, ""))

    clock = time.monotonic()
    folders = [work / f"shard_{k}_of_{n}" for k in range(1, n + 1)]
    for k, folder in enumerate(folders, 1):
        timed([h, "run", mc, "--shard", f"{k}/{n}", "--out", folder])
    timed([h, "merge", "--out", work / "merged", *folders])
    shards_s = time.monotonic() - clock
    identical = "identical" if same(work / "whole", work / "merged") else "DIFFERENT"
    rows.append((f"{n} shards in turn + merge", shards_s, None, f"{shards_s / whole_s - 1:+.1%}, {identical}"))

    from distributed import Client, LocalCluster

    clock = time.monotonic()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            started = time.monotonic() - clock
            harness_dask.run_shards(client, h, mc, n, work / "dask", log=lambda _: None)
    dask_s = time.monotonic() - clock
    identical = "identical" if same(work / "whole", work / "dask") else "DIFFERENT"
    rows.append(
        (f"{n} shards on Dask LocalCluster (2 workers) + merge", dask_s, None, f"{dask_s / whole_s - 1:+.1%} (cluster start {started:.1f} s), {identical}")
    )

    short = scenario(work, a.memory_runs, short=True)
    mem_s, mem_mb = timed([h, "run", short, "--out", work / "short"])
    rows.append((f"{a.memory_runs} runs of 0.5 s, whole", mem_s, mem_mb, f"{a.memory_runs / mem_s:.0f} runs/s"))

    print(f"{'what':<52} {'wall s':>8} {'peak MB':>8}  vs whole")
    for what, seconds, mb, note in rows:
        print(f"{what:<52} {seconds:8.1f} {'' if mb is None else f'{mb:8.1f}':>8}  {note}")
    print(f"outputs in {work}")


if __name__ == "__main__":
    main()
