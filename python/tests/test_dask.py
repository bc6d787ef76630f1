"""The studies on a Dask LocalCluster of two worker processes, against the command line."""

import json
import subprocess

import pytest
from dask.distributed import Client, LocalCluster

import rotoropt
import rotoropt.dask
from conftest import cli_json, cli_path, small_problem


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture
def small_file(tmp_path):
    path = tmp_path / "small.json"
    path.write_text(json.dumps(small_problem(damping=False)))
    return path


def test_the_dask_sweep_equals_the_cli_sweep(client, small_file):
    cli = cli_json("sweep", str(small_file), "--vary", "cg_offset", "--over=-0.002,0,0.002",
                   "--floquet-steps", "180")
    ours = rotoropt.dask.sweep(small_file, "cg_offset", "-0.002,0,0.002", client,
                               floquet_steps=180)
    assert ours == cli
    assert [c["status"] for c in ours["cases"]] == ["ok"] * 3
    assert rotoropt.sweep(small_file, "cg_offset", [-0.002, 0.0, 0.002], floquet_steps=180) == cli


def test_the_dask_starts_equal_the_cli_starts(client, small_file, tmp_path):
    problem = json.loads(small_file.read_text())
    problem["optimization"]["max_iterations"] = 3
    small_file.write_text(json.dumps(problem))
    done = subprocess.run(
        [cli_path(), "optimize", str(small_file), "--starts", "2", "--out", str(tmp_path / "cli")],
        capture_output=True, text=True, check=False,
    )
    # Exit 1 where no start converged in three iterations: the comparison is written.
    assert done.returncode in (0, 1), done.stderr
    cli = json.loads((tmp_path / "cli" / "comparison.json").read_text())
    ours = rotoropt.dask.optimize_starts(small_file, tmp_path / "dask", 2, client)
    assert ours == cli
    assert json.loads((tmp_path / "dask" / "comparison.json").read_text()) == cli
    assert (tmp_path / "dask" / "start-1" / "summary.json").is_file()
