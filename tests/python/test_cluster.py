"""The shards of a Monte Carlo study on a Dask cluster (python/harness_dask.py): a
LocalCluster of 2 worker processes, started here, runs 4 shards of the closed loop
over the paper's plant box, and the merge is byte-identical to one unsharded
`harness run`; a failing shard is named and nothing is merged."""

import os
import stat

import pytest

import harness_dask
from conftest import FMU_DIR, ROOT

OUTPUTS = ["runs.csv", "summary.json", "envelope_y.csv", "envelope_y.svg"]


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def scenario(tmp_path_factory, plant_fmu, controller_fmu):
    """The shipped Monte Carlo scenario, 60 runs stopped at 6 s (the fault is at 5 s)."""
    text = (ROOT / "scenarios" / "fixed_scheduling_mc.toml").read_text()
    text = text.replace("runs = 200", "runs = 60").replace("stop = 10.0", "stop = 6.0")
    path = tmp_path_factory.mktemp("study") / "mc.toml"
    path.write_text(text.replace("../target/fmu", str(FMU_DIR)))
    return path


def test_shards_on_a_local_dask_cluster_merge_into_the_unsharded_bytes(client, harness, scenario, tmp_path):
    whole = tmp_path / "whole"
    harness.run("run", scenario, "--out", whole)
    merged = tmp_path / "merged"
    lines = []
    harness_dask.run_shards(client, harness.path, scenario, 4, merged, log=lines.append)
    hosts = {line for line in lines if line.startswith("shard ")}
    assert len(hosts) == 4, lines
    for name in OUTPUTS:
        assert (whole / name).read_bytes() == (merged / name).read_bytes(), name
    for k in range(1, 5):
        assert (merged / "shards" / f"shard_{k}_of_4" / "manifest.json").is_file()


def test_a_failing_shard_is_named_and_nothing_is_merged(client, harness, scenario, tmp_path):
    # A harness that fails its shard 2 and runs the others.
    wrapper = tmp_path / "flaky-harness"
    wrapper.write_text(
        "#!/bin/sh\n"
        'case "$*" in *"--shard 2/3"*) echo "shard 2 lost its node" >&2; exit 3;; esac\n'
        f'exec "{harness.path}" "$@"\n'
    )
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IXUSR)
    merged = tmp_path / "merged"
    with pytest.raises(harness_dask.ShardFailed) as e:
        harness_dask.run_shards(client, wrapper, scenario, 3, merged, log=lambda _: None)
    message = str(e.value)
    assert "shard 2/3" in message and "exit status 3" in message and "lost its node" in message, message
    assert "shard 1/3" not in message and "shard 3/3" not in message, message
    assert not (merged / "runs.csv").exists()
    assert (merged / "shards" / "shard_3_of_3" / "manifest.json").is_file()


def test_the_command_line_starts_its_own_local_cluster(harness, scenario, tmp_path):
    out = tmp_path / "cli"
    code = harness_dask.main(
        [str(scenario), "--shards", "2", "--workers", "2", "--out", str(out), "--harness", str(harness.path)]
    )
    assert code == 0
    assert os.path.isfile(out / "summary.json")


def test_the_slurm_scripts_run_as_array_tasks_and_merge(harness, scenario, tmp_path):
    """scripts/slurm as Slurm would run them (SLURM_ARRAY_TASK_ID set per task)."""
    import subprocess

    whole = tmp_path / "whole"
    harness.run("run", scenario, "--out", whole)
    work, out, scripts = tmp_path / "work", tmp_path / "merged", ROOT / "scripts" / "slurm"
    env = {**os.environ, "HARNESS": str(harness.path)}
    for k in (2, 1, 3):
        subprocess.run(
            ["bash", scripts / "mc_shard.sbatch", scenario, work, "3"],
            env={**env, "SLURM_ARRAY_TASK_ID": str(k)},
            check=True,
            capture_output=True,
        )
    subprocess.run(["bash", scripts / "mc_merge.sbatch", work, out, "3"], env=env, check=True, capture_output=True)
    for name in OUTPUTS:
        assert (whole / name).read_bytes() == (out / name).read_bytes(), name


def test_the_readme_shows_the_slurm_scripts_as_they_are():
    page = (ROOT / "docs" / "monte-carlo.md").read_text()
    for name in ("mc_shard.sbatch", "mc_merge.sbatch"):
        script = (ROOT / "scripts" / "slurm" / name).read_text()
        assert f"```bash\n{script}```" in page, f"docs/monte-carlo.md does not show scripts/slurm/{name} as it is"
