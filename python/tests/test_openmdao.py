"""The OpenMDAO component: its exact partials against OpenMDAO's own central differences,
and an OpenMDAO-driven optimisation (SLSQP) against `rotoropt optimize`."""

import numpy as np
import openmdao.api as om
import pytest

import rotoropt
from conftest import small_problem
from rotoropt.openmdao import RotorComponent, input_name

# A partial this small is exactly zero in the model (a frequency against a stiffness
# it does not see: 1e-25 and below); the smallest that are not are above 1e-4. Central
# differences give an exactly zero partial as round-off, which the absolute floor bounds:
# a frequency's round-off of 1e-14 over steps of 1e-4 of the variables is about 1e-9.
EXACTLY_ZERO = 1e-15
ZERO_FLOOR = 1e-7

def om_problem(problem):
    """An OpenMDAO problem with the component at its top, every name promoted."""
    prob = om.Problem(reports=False)
    component = RotorComponent(problem)
    prob.model.add_subsystem("rotor", component, promotes=["*"])
    return prob, component


def test_inputs_and_outputs_are_named_as_the_problem_names_them():
    _, component = om_problem(small_problem())
    assert component.inputs == ["nsm_3", "ei_lag_3"]
    assert input_name("ei_lag[3]") == "ei_lag_3"
    for name in ("fz_4p", "mz_4p", "frequency_lag_2", "damping_ratio_lag_1"):
        assert name in component._outputs
    assert "mass" in " ".join(component.constraint_names)


def test_check_partials_agrees_with_the_exact_partials():
    prob, component = om_problem(small_problem())
    prob.setup()
    prob.run_model()
    data = prob.check_partials(
        method="fd", form="central", step=1e-4, step_calc="rel_element",
        out_stream=None, compact_print=True,
    )
    checked = 0
    for (of, wrt), d in data["rotor"].items():
        exact = np.atleast_1d(d["J_fwd"]).ravel()
        fd = d["J_fd"][0] if isinstance(d["J_fd"], list) else d["J_fd"]
        for e, f in zip(exact, np.atleast_1d(fd).ravel()):
            if abs(e) <= EXACTLY_ZERO:
                assert abs(f) <= ZERO_FLOOR, f"d {of} / d {wrt}: exactly zero, differences {f}"
                continue
            checked += 1
            assert abs(e - f) <= 1e-5 * abs(f), f"d {of} / d {wrt}: exact {e}, differences {f}"
    # Every output's partials but those exactly zero: most of them.
    assert checked >= len(data["rotor"]) // 2


def test_slsqp_in_openmdao_reaches_the_objective_of_rotoropt_optimize(tmp_path):
    problem = small_problem()
    problem["optimization"]["max_iterations"] = 40
    ours = rotoropt.optimize(problem, tmp_path / "run")
    assert ours["status"] == "Converged", ours["status"]

    prob, component = om_problem(problem)
    for name in component.inputs:
        lower, upper = component.bounds(name)
        # Each variable scaled to [0, 1] over its bounds, as the SQP scales it.
        prob.model.add_design_var(name, lower=lower, upper=upper, ref0=lower, ref=upper)
    prob.model.add_objective("objective")
    prob.model.add_constraint("constraints", upper=0.0)
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-10, maxiter=100, disp=False)
    prob.setup()
    prob.run_driver()
    objective = float(prob.get_val("objective")[0])
    assert max(prob.get_val("constraints")) <= 1e-6
    assert abs(objective - ours["objective"]) <= 1e-3 * ours["objective"], (
        objective, ours["objective"], {n: float(prob.get_val(n)[0]) for n in component.inputs},
    )
