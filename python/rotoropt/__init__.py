"""rotoropt from Python: the trimmed aeroelastic analysis of a helicopter rotor, its exact
design sensitivities, its stability and its optimisation for low vibration.

Every function takes a problem as a path (``str`` or ``os.PathLike``) to a problem file,
or as a ``dict`` in the problem file's format (named ``<dict>`` in errors), and returns
the dictionary the command line prints with ``--json``: the same numbers to the bit, as
both come from the same library code and its JSON. A problem rotoropt refuses raises
:class:`ProblemError` (a ``ValueError``) whose message names the field; an analysis
that fails raises :class:`AnalysisError` (a ``RuntimeError``) with the reason (the
residual history of a trim that did not converge). The analyses release the GIL.

``rotoropt.openmdao`` has the OpenMDAO component, ``rotoropt.dask`` the studies on a
Dask cluster.
"""

import json
import os
import warnings

import numpy as np

from . import _rotoropt
from ._rotoropt import AnalysisError, ProblemError

__all__ = [
    "AnalysisError",
    "ProblemError",
    "analyze",
    "optimize",
    "sensitivity",
    "stability",
    "sweep",
    "source",
]

_MAX_ITERATIONS, _TOLERANCE = _rotoropt.newton_defaults()
FLOQUET_STEPS = _rotoropt.floquet_steps()
"""The default Runge-Kutta steps a revolution of a Floquet analysis (``--steps``)."""


def source(problem):
    """The problem's JSON text and the name its errors give it: a path's file as
    rotoropt reads it (refused as the command line refuses it), or a dict as JSON named
    ``<dict>``."""
    if isinstance(problem, dict):
        return json.dumps(problem), "<dict>"
    if isinstance(problem, (str, os.PathLike)):
        path = os.fspath(problem)
        return _rotoropt.read_problem(path), path
    raise TypeError(
        f"a problem is a path to a problem file or a dict in its format, not {type(problem).__name__}"
    )


def _warn(name, report):
    """Warns, as the command line does on stderr, where a solution lies outside the
    model's validity (the report keeps them as ``warnings`` too)."""
    for w in report.get("warnings", []):
        warnings.warn(f"{name}: {w['message']}", stacklevel=3)


def analyze(problem, *, max_iterations=_MAX_ITERATIONS, tolerance=_TOLERANCE, stability_steps=None):
    """``rotoropt analyze --json``: the trim, the hub loads and what drives them, and
    with ``stability_steps`` (Runge-Kutta steps a revolution, e.g. ``FLOQUET_STEPS``)
    the stability too."""
    text, name = source(problem)
    report = json.loads(_rotoropt.analyze(text, name, max_iterations, tolerance, stability_steps))
    _warn(name, report)
    return report


def sensitivity(problem, *, method="auto", azimuths_deg=(0.0,), stability_steps=None):
    """``rotoropt sensitivity --json`` with an exact method (``"auto"``, ``"direct"`` or
    ``"adjoint"``): every output's value and gradient over the design variables, and the
    damping's with ``stability_steps``.

    Besides the command line's keys, ``"output_names"`` lists the outputs in order,
    ``"jacobian"`` is their gradients as a 2-D numpy array (outputs x design variables,
    in the order of ``"design_variables"``) and ``"values"`` their values as a 1-D one.
    """
    text, name = source(problem)
    report = json.loads(
        _rotoropt.sensitivity(text, name, method, [float(a) for a in azimuths_deg], stability_steps)
    )
    _warn(name, report)
    names = list(report["outputs"])
    report["output_names"] = names
    report["values"] = np.array([report["outputs"][o]["value"] for o in names])
    report["jacobian"] = np.array(
        [report["outputs"][o]["gradient"] for o in names], dtype=float
    ).reshape(len(names), len(report["design_variables"]))
    return report


def stability(problem, *, steps=FLOQUET_STEPS):
    """``rotoropt stability --json``: the hover eigenanalysis (at zero advance ratio) or
    the Floquet stability of every mode, with ``steps`` Runge-Kutta steps a revolution."""
    text, name = source(problem)
    report, validity = _rotoropt.stability(text, name, steps)
    _warn(name, {"warnings": json.loads(validity)})
    return json.loads(report)


def optimize(problem, out, *, resume=False, force=False, starts=None, progress=None):
    """``rotoropt optimize PROBLEM --out OUT``: the SQP run in the locked, resumable run
    directory ``out`` (``resume`` continues the run there, ``force`` replaces it),
    returning its ``summary.json`` (whether or not it converged: see ``"status"``).
    ``progress``, if given, is called with each iteration's record (a dict, as
    ``history.json`` holds it).

    With ``starts=N``, ``optimize --starts N``: N runs from space-filling starts in
    ``out/start-K``, returning ``comparison.json``."""
    text, name = source(problem)
    out = os.fspath(out)
    if starts is not None:
        return json.loads(_rotoropt.optimize_starts(text, name, out, resume, force, int(starts)))
    callback = None if progress is None else (lambda record: progress(json.loads(record)))
    return json.loads(_rotoropt.optimize(text, name, out, resume, force, callback))


def sweep_arguments(problem, vary, values, *, nsm_fraction=None, nsm_offset=None,
                    floquet_steps=FLOQUET_STEPS, max_iterations=_MAX_ITERATIONS):
    """The arguments of a sweep as the extension takes them: ``values`` a list of numbers
    or the command line's ``--over`` text (``"start:stop:count"`` or ``"a,b,c"``)."""
    text, name = source(problem)
    if isinstance(values, str):
        values = _rotoropt.sweep_values(values)
    return {
        "text": text,
        "name": name,
        "vary": vary,
        "values": [float(v) for v in values],
        "nsm_fraction": nsm_fraction,
        "nsm_offset": nsm_offset,
        "floquet_steps": int(floquet_steps),
        "max_iterations": int(max_iterations),
    }


def sweep(problem, vary, values, **options):
    """``rotoropt sweep PROBLEM --vary VARY --over VALUES --json``: every case trimmed
    with its loads, frequencies and Floquet stability, in parallel in this process.
    ``options``: ``nsm_fraction``, ``nsm_offset``, ``floquet_steps``, ``max_iterations``
    as the command line's. ``rotoropt.dask.sweep`` runs the cases on a Dask cluster."""
    return json.loads(_rotoropt.run_sweep(sweep_arguments(problem, vary, values, **options)))
