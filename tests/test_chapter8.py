"""Notebook 08 (digital sliding modes): the pieces it builds in its own cells, anchored outside it.

The describing-function model's limit-cycle frequency against harmonic balance solved with scipy
(a bracketed root of Im H(jw) = 0 on the same rational H, and of the exact-delay phase condition),
python-control's Nyquist intersection against it, the servo-lag plant on both backends, and the
one-sample-delay stage against the law evaluated on the previous sample's state. The notebook's
functions and classes are taken from its cells (their definitions only), so the test checks the
notebook's code, not a copy of it.
"""

import ast
import warnings
from dataclasses import dataclass
from pathlib import Path

import control as ct
import nbformat
import numpy as np
import pytest
from scipy.optimize import brentq

import smclab
from smclab.disturbances import Sinusoid
from smclab.gains import table_5_1
from smclab.laws import ImplicitFOSMC
from smclab.params import BallBeamParams
from smclab.sensors import Sensor

NB = Path(__file__).resolve().parents[1] / "notebooks" / "08_digital_sliding_modes.ipynb"
TS = 1e-3
K = table_5_1("simulation")["FOSMC"].law_arguments()["K"]


def _definitions(*names):
    """The notebook's top-level functions and classes of these names, executed in a namespace."""
    nb = nbformat.read(NB, as_version=4)
    params = next(c for c in nb.cells if "parameters" in c.metadata.get("tags", []))
    ns = {"ct": ct, "np": np, "smclab": smclab, "dataclass": dataclass, "BallBeamParams": BallBeamParams,
          "Sensor": Sensor}
    exec(compile(params.source, "parameters", "exec"), ns)
    found = set()
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for node in ast.parse(cell.source).body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name in names:
                exec(compile(ast.Module([node], []), NB.name, "exec"), ns)
                found.add(node.name)
    assert found == set(names), f"notebook 08 no longer defines {set(names) - found}"
    return ns


@pytest.fixture(scope="module")
def nb():
    return _definitions("loop_model", "crossover", "ServoParams", "servo_params", "ServoBallBeam",
                        "FourStates", "OneSampleDelay")


@pytest.mark.parametrize("tau", [0.002, 0.01, 0.05])
def test_the_predicted_frequency_is_harmonic_balance_solved_by_scipy(nb, tau):
    H = nb["loop_model"](tau, TS / 2)
    w_star = nb["crossover"](H)
    num, den = (np.asarray(c[0][0], dtype=float) for c in (H.num, H.den))
    imag = lambda w: (np.polyval(num, 1j * w) / np.polyval(den, 1j * w)).imag  # noqa: E731
    root = brentq(imag, 0.3 / tau, 3 / TS, xtol=1e-12, rtol=1e-15)
    assert w_star == pytest.approx(root, rel=1e-6)
    assert np.real(H(1j * root)) < 0                                    # the negative real axis: -1/N(a)
    # the exact delay's phase condition, -pi/2 - atan(w tau) - w Ts/2 = -pi: the Pade model is that close
    exact = brentq(lambda w: np.arctan(w * tau) + w * TS / 2 - np.pi / 2, 1e-3 / tau, 1e3 / tau, xtol=1e-12)
    assert w_star == pytest.approx(exact, rel=1e-6)


def test_python_controls_intersection_agrees_with_the_crossover_and_the_relays_amplitude(nb):
    tau = 0.01
    H = nb["loop_model"](tau, TS / 2)
    Hn = nb["loop_model"](1.0, TS / (2 * tau))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resp = ct.describing_function_response(Hn, ct.relay_hysteresis_nonlinearity(K * tau, 0.0),
                                               np.geomspace(1e-5, 1.0, 200),
                                               omega=np.geomspace(0.1, 10 * tau / TS, 600))
    (a, w_n), = resp.intersections
    w_star = nb["crossover"](H)
    assert w_n / tau == pytest.approx(w_star, rel=1e-3)
    assert a == pytest.approx(4 * K * abs(H(1j * w_star)) / np.pi, rel=1e-3)   # a* = 4 K |H| / pi


def _servo_runs(nb, tau, backend, sensor=None, t_final=0.3, disturbance=Sinusoid(0.2, 2.0, offset=0.1)):
    plant = nb["ServoBallBeam"](nb["servo_params"](tau))
    law = smclab.FOSMC(**table_5_1("simulation")["FOSMC"].law_arguments(), reference=0.22)
    kw = {"sensor": sensor} if sensor is not None else {"controller_model": smclab.BallBeam()}
    return smclab.simulate(plant, law, [0.22, 0.0, 0.0, 0.0, 0.0], t_final, Ts=TS, backend=backend,
                           disturbance=disturbance, **kw)


def test_the_servo_plant_runs_alike_compiled_and_with_the_four_state_measurement(nb):
    a = _servo_runs(nb, 0.01, "numba")
    b = _servo_runs(nb, 0.01, "numpy", sensor=nb["FourStates"]())
    assert a.ok and b.ok
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
    # the servo state is the lag's: tau rho_a' = rho - rho_a, so over a period rho_a moves towards the held rho
    c = _servo_runs(nb, 0.01, "numba", disturbance=None)
    rho_a, u = c.x[4], c.u
    predicted = u[:-1] + (rho_a[:-1] - u[:-1]) * np.exp(-TS / 0.01)
    # one RK4 step of a linear lag is e^(-h/tau)'s Taylor polynomial of degree 4: error <= (h/tau)^5/120
    rk4_error = (TS / 0.01) ** 5 / 120 * np.abs(rho_a[:-1] - u[:-1])
    assert np.all(np.abs(rho_a[1:] - predicted) <= 1.01 * rk4_error + 1e-12)


def test_the_delay_stage_hands_the_law_the_previous_samples_state(nb):
    res = _servo_runs(nb, 0.005, "numpy", sensor=nb["OneSampleDelay"](), t_final=0.05)
    law = smclab.FOSMC(**table_5_1("simulation")["FOSMC"].law_arguments(), reference=0.22)
    form = smclab.BallBeam().normal_form
    for k in range(1, res.t.size - 1):
        expected = law.evaluate(res.t[k], {}, form.evaluate(res.x[:4, k - 1])).u
        assert res.u[k] == pytest.approx(float(expected), rel=1e-12, abs=1e-12)


def test_the_implicit_law_runs_on_the_servo_plant_compiled():
    """The implicit law's kernel under the five-state plant: the same numbers as numpy's."""
    nb = _definitions("ServoParams", "servo_params", "ServoBallBeam", "FourStates")
    plant = nb["ServoBallBeam"](nb["servo_params"](0.02))
    law = ImplicitFOSMC(**table_5_1("simulation")["FOSMC"].law_arguments(), reference=0.22, Ts=TS)
    x0 = [0.22, 0.0, 0.0, 0.0, 0.0]
    a = smclab.simulate(plant, law, x0, 0.3, Ts=TS, controller_model=smclab.BallBeam(), backend="numba")
    b = smclab.simulate(plant, law, x0, 0.3, Ts=TS, sensor=nb["FourStates"](), backend="numpy")
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
