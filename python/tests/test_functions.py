"""The four functions against the command line's --json, and their errors."""

import json

import numpy as np
import pytest

import rotoropt
from conftest import PROBLEMS, assert_close, cli_json, small_problem

BASELINE = PROBLEMS / "lim-chopra-baseline.json"


@pytest.mark.parametrize("name", ["lim-chopra-baseline.json", "lim-chopra-baseline-si.json"])
def test_analyze_equals_the_cli(name):
    path = PROBLEMS / name
    assert_close(rotoropt.analyze(path), cli_json("analyze", str(path)), rel=1e-12)


def test_analyze_of_a_dict_equals_that_of_its_file():
    as_dict = json.loads(BASELINE.read_text())
    assert rotoropt.analyze(as_dict) == rotoropt.analyze(str(BASELINE))


def test_a_bad_field_is_a_problem_error_naming_it():
    p = json.loads(BASELINE.read_text())
    p["blade"]["elements"][2]["ei_lag"] = -0.0268
    with pytest.raises(rotoropt.ProblemError, match=r"<dict>: blade\.elements\[2\]\.ei_lag = -0\.0268"):
        rotoropt.analyze(p)
    p = json.loads(BASELINE.read_text())
    p["blade"]["elements"][0]["ei_lagg"] = 1.0
    with pytest.raises(ValueError, match=r"blade\.elements\[0\]\.ei_lagg: unknown field `ei_lagg`"):
        rotoropt.analyze(p)
    with pytest.raises(rotoropt.ProblemError, match="cannot read the problem file"):
        rotoropt.analyze(PROBLEMS / "no-such-file.json")


def test_a_trim_that_does_not_converge_is_an_analysis_error_with_its_residuals():
    with pytest.raises(rotoropt.AnalysisError, match="iteration") as raised:
        rotoropt.analyze(BASELINE, max_iterations=1)
    assert isinstance(raised.value, RuntimeError)


def test_sensitivity_equals_the_cli_with_the_jacobian_as_an_array(tmp_path):
    path = tmp_path / "small.json"
    path.write_text(json.dumps(small_problem()))
    ours = rotoropt.sensitivity(path)
    jacobian, names = ours.pop("jacobian"), ours.pop("output_names")
    values = ours.pop("values")
    assert_close(ours, cli_json("sensitivity", str(path)), rel=1e-12)
    assert isinstance(jacobian, np.ndarray)
    assert jacobian.shape == (len(names), 2)
    assert ours["design_variables"] == ["nsm[3]", "ei_lag[3]"]
    k = names.index("fz_4p")
    assert list(jacobian[k]) == ours["outputs"]["fz_4p"]["gradient"]
    assert values[k] == ours["outputs"]["fz_4p"]["value"]


def test_sensitivity_with_damping_adds_the_damping_outputs(tmp_path):
    path = tmp_path / "small.json"
    path.write_text(json.dumps(small_problem()))
    ours = rotoropt.sensitivity(path, stability_steps=64)
    assert "damping_ratio_lag_1" in ours["outputs"]
    cli = cli_json("sensitivity", str(path), "--stability", "--steps", "64")
    for o in ("damping_ratio_lag_1", "fz_4p"):
        assert_close(ours["outputs"][o], cli["outputs"][o], rel=1e-12)


def test_sensitivity_without_design_variables_names_the_field():
    p = json.loads(BASELINE.read_text())
    p.pop("design_variables", None)
    with pytest.raises(rotoropt.ProblemError, match="<dict>: design_variables = absent"):
        rotoropt.sensitivity(p)


def test_stability_equals_the_cli(tmp_path):
    p = small_problem()
    p["flight"]["advance_ratio"] = 0.0
    path = tmp_path / "hover.json"
    path.write_text(json.dumps(p))
    ours = rotoropt.stability(path)
    assert ours["method"] == "hover eigenanalysis"
    assert_close(ours, cli_json("stability", str(path)), rel=1e-12)


def test_optimize_writes_the_run_and_returns_its_summary(tmp_path):
    p = small_problem(damping=False)
    p["optimization"]["max_iterations"] = 3
    records = []
    summary = rotoropt.optimize(p, tmp_path / "run", progress=records.append)
    written = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary == written
    assert [r["iteration"] for r in records] == list(range(len(records)))
    with pytest.raises(ValueError, match="earlier run"):
        rotoropt.optimize(p, tmp_path / "run")
