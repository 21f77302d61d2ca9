"""Test set-up, and the thesis' model written out independently of smclab.

The symbolic ball-and-beam below is transcribed from (4.44) with the
parameter values loaded from data/, so tests can check smclab's model and
canonical form against it rather than against smclab itself.
"""

import numpy as np
import pytest
import sympy as sp

import smclab

# Notebooks under tests/fixtures are inputs of test_report.py (one raises on
# purpose), not notebooks whose committed outputs nbval should validate.
collect_ignore = ["fixtures"]

# nbval's set-up (kernel environment, sanitize file, font cache) is the plugin
# smclab/_nbval_setup.py, loaded by pyproject.toml's addopts.


@pytest.fixture(scope="session")
def thesis_ball_beam():
    """(4.44) in sympy: state symbols, input, right-hand side, numeric parameters."""
    p = smclab.BallBeamParams.from_table()
    x1, x2, x3, x4, rho = sp.symbols("x1 x2 x3 x4 rho", real=True)
    g, m, M, L, T1, T2, T4 = (sp.Float(v) for v in (p.g, p.m, p.M, p.L, p.T1, p.T2, p.T4))
    rhs = sp.Matrix([
        x2,
        -g * sp.sin(x3) / T4,
        x4,
        (rho - (2 * m * x1 * x2 + T2) * x4 - (m * g * x1 + L / 2 * M * g) * sp.cos(x3))
        / (m * x1 ** 2 + T1),
    ])
    return {"x": (x1, x2, x3, x4), "u": rho, "rhs": rhs, "params": p}


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """``quick_run(notebook, parameters)``: the notebook executed by ``smclab report``'s
    runner with short parameters, its JSON results (each chapter's module-scoped
    ``quick_results`` fixture calls it once). Its figures are not drawn: the tests read
    its results."""
    import json

    from smclab import report as rp

    def run(notebook, parameters):
        out = tmp_path_factory.mktemp(notebook.stem)
        result = rp.run_notebook(notebook, out, parameters, progress=False, figures=False)
        assert result.status == "ok", result.error
        return json.loads((out / f"{notebook.stem}.json").read_text())
    return run


def random_ball_beam_states(rng, n):
    """States well inside the ball-and-beam's domain."""
    return np.vstack([rng.uniform(0.02, 0.38, n), rng.uniform(-0.5, 0.5, n),
                      rng.uniform(-1.2, 1.2, n), rng.uniform(-2, 2, n)])
