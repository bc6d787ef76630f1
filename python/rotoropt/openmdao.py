"""The rotor as an OpenMDAO component, with exact partials of the trimmed aeroelastic
hub loads.

Inputs: the problem's design variables, each a scalar named as in the problem file with
its element index after an underscore (``ei_lag[3]`` is ``ei_lag_3``: OpenMDAO names are
Python identifiers), starting at the file's values. Outputs, named as ``rotoropt
sensitivity`` names them: the N_b/rev hub loads (``fx_4p`` ... ``mz_4p`` for four
blades), the kept modes' frequencies (``frequency_flap_1``, ...) in forward flight, the
damping ratios (``damping_ratio_lag_1``, ...) of the hover eigenanalysis (the design at
zero advance ratio), and where the problem has an optimization section, ``objective``
(what ``rotoropt optimize`` minimises: the weighted sum of squares of the N_b/rev loads
normalised by the file design's) and ``constraints`` (its constraints, each ``<= 0``, in
the order of ``component.constraint_names``). Every partial is the library's exact
derivative (direct method; the damping's through the eigenproblem), the trim converged to
1e-12.
"""

import json

import numpy as np
import openmdao.api as om

from . import _rotoropt, source


def input_name(variable):
    """The OpenMDAO name of a design variable: ``ei_lag[3]`` -> ``ei_lag_3``."""
    return variable.replace("[", "_").replace("]", "")


class RotorComponent(om.ExplicitComponent):
    """The rotor of ``problem`` (a path or a dict in the problem file's format) as an
    OpenMDAO ExplicitComponent: see the module's documentation for its inputs and
    outputs."""

    def initialize(self):
        self.options.declare("problem", desc="a problem file's path, or a dict in its format")

    def __init__(self, problem=None, **kwargs):
        super().__init__(**kwargs)
        if problem is not None:
            self.options["problem"] = problem
        text, name = source(self.options["problem"])
        self._model = _rotoropt.Model(text, name)
        self.design_variables = self._model.design_variables()
        self.inputs = [input_name(v[0]) for v in self.design_variables]
        self.constraint_names = self._model.constraint_names()
        start = self._model.values([v[1] for v in self.design_variables])
        self._outputs = list(json.loads(start)["outputs"])
        self._optimizes = json.loads(start)["objective"] is not None

    def bounds(self, name):
        """The lower and upper bounds of input ``name`` from the problem file."""
        _, _, lower, upper, _ = self.design_variables[self.inputs.index(name)]
        return lower, upper

    def setup(self):
        for name, (_, value, _, _, _) in zip(self.inputs, self.design_variables):
            self.add_input(name, val=value)
        for name in self._outputs:
            self.add_output(name)
        if self._optimizes:
            self.add_output("objective")
            self.add_output("constraints", shape=len(self.constraint_names))
        # Every output depends on every design variable in general (dense partials).
        self.declare_partials("*", "*")

    def _x(self, inputs):
        return [float(inputs[name][0]) for name in self.inputs]

    def compute(self, inputs, outputs):
        values = json.loads(self._model.values(self._x(inputs)))
        for name, value in values["outputs"].items():
            outputs[name] = value
        if self._optimizes:
            outputs["objective"] = values["objective"]
            outputs["constraints"] = values["constraints"]

    def compute_partials(self, inputs, partials):
        # The model keeps the analyses of the design compute saw last: only the
        # derivative solves are paid for here.
        grads = json.loads(self._model.partials(self._x(inputs)))
        if self._optimizes:
            rows = np.asarray(grads["constraints"], dtype=float).reshape(
                len(self.constraint_names), len(self.inputs)
            )
        for j, wrt in enumerate(self.inputs):
            for name, gradient in grads["outputs"].items():
                partials[name, wrt] = gradient[j]
            if self._optimizes:
                partials["objective", wrt] = grads["objective"][j]
                partials["constraints", wrt] = rows[:, j]
