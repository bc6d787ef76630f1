"""Shared fixtures: the repository's problem files, the command line to compare with,
and a small version of the shipped optimisation problem that runs in seconds."""

import copy
import json
import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
PROBLEMS = REPO / "problems"


def cli_path():
    """The `rotoropt` binary: $ROTOROPT_CLI, else the release build in the cargo target
    directory (CARGO_TARGET_DIR or the repository's target/), else on PATH."""
    if os.environ.get("ROTOROPT_CLI"):
        return os.environ["ROTOROPT_CLI"]
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    built = target / "release" / "rotoropt"
    if built.is_file():
        return str(built)
    found = shutil.which("rotoropt")
    if found is None:
        pytest.fail("no rotoropt binary: build it (cargo build --release) or set ROTOROPT_CLI")
    return found


def cli_json(*args, cwd=None):
    """What `rotoropt ARGS --json` prints, parsed."""
    done = subprocess.run(
        [cli_path(), *args, "--json"], capture_output=True, text=True, cwd=cwd, check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def small_problem(damping=True):
    """The shipped optimisation problem cut down as tests/optimization_studies.rs cuts it:
    two design variables at the 70% span element (which carries 0.01 m0 of non-structural
    mass, so that the mass and inertia constraints have derivatives there), five modes,
    four time elements; with the hover damping constraints unless `damping` is false."""
    p = json.loads((PROBLEMS / "lim-chopra-optimization.json").read_text())
    p["blade"]["elements"][3]["nsm"] = 0.01
    p["design_variables"] = [
        {"kind": "nsm", "elements": [3], "lower": 0.0, "upper": 0.05},
        {"kind": "ei_lag", "elements": [3], "lower": 0.01876, "upper": 0.03484},
    ]
    if not damping:
        p["optimization"]["damping"] = []
    p["discretisation"]["modes"] = {"flap": 2, "lag": 2, "torsion": 1, "axial": 0}
    p["discretisation"]["time_elements"] = 4
    return copy.deepcopy(p)


@pytest.fixture
def small():
    return small_problem()


def assert_close(a, b, rel=1e-12, path="."):
    """Equal structures whose numbers agree to `rel` (relative to the larger)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{path}: {list(a)} vs {list(b)}"
        for k in a:
            assert_close(a[k], b[k], rel, f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_close(x, y, rel, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= rel * max(abs(a), abs(b)), f"{path}: {a} vs {b}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"
