"""Notebook 08 (digital sliding modes): the pieces it builds in its own cells, anchored outside it.

The describing-function loop against python-control's own linearisation of the closed loop
(servo, ball and beam and the law, written out here from (5.6), its whole output through the hold's
delay, closed with python-control's feedback), its
limit-cycle frequency against harmonic balance solved with scipy on that loop (a bracketed root
of Im H(jw) = 0, and of the exact-delay phase condition), the implicit law's sampled loop against
python-control's feedback, python-control's Nyquist intersection against the crossover, the
servo-lag plant on both backends, and the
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
from smclab.data import scenario
from smclab.disturbances import Sinusoid
from smclab.gains import table_5_1
from smclab.laws import ImplicitFOSMC
from smclab.laws.common import surface
from smclab.laws.fosmc import fosmc_switched
from smclab.params import BallBeamParams
from smclab.sensors import Sensor

NB = Path(__file__).resolve().parents[1] / "notebooks" / "08_digital_sliding_modes.ipynb"
TS = 1e-3
K = table_5_1("simulation")["FOSMC"].law_arguments()["K"]
R_D = scenario("set_point")["r_d"]


def _definitions(*names):
    """The notebook's top-level functions and classes of these names, executed in a namespace."""
    nb = nbformat.read(NB, as_version=4)
    params = next(c for c in nb.cells if "parameters" in c.metadata.get("tags", []))
    ns = {"ct": ct, "np": np, "smclab": smclab, "dataclass": dataclass,
          "BallBeamParams": BallBeamParams, "Sensor": Sensor, "rows": table_5_1("simulation"), "r_d": R_D, "surface": surface,
          "fosmc_switched": fosmc_switched}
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
    return _definitions("loop_pieces", "closed_loop", "loop_model", "crossover",
                        "sampled_loop_pole", "ServoParams", "servo_params", "ServoBallBeam",
                        "FourStates", "OneSampleDelay")


def _plant_by_python_control(tau):
    """Servo input ``rho`` to ``sigma`` and to FOSMC's equivalent part, by ct.linearize.

    The law is (5.6) written out here,
    ``rho = (-(c_1 e_2 + c_2 e_3 + c_3 e_4) - phi + relay) / gamma``; returns the two transfer
    functions and ``d rho / d relay``. The equilibrium is the servo input that holds the ball at
    ``r_d`` (a bracketed root of the beam's acceleration), not the notebook's.
    """
    defs = _definitions("ServoParams", "servo_params", "ServoBallBeam")
    servo = defs["ServoBallBeam"](defs["servo_params"](tau))
    p, form = servo.params, smclab.BallBeam().normal_form
    c = np.asarray(table_5_1("simulation")["FOSMC"].law_arguments()["c"], dtype=float)
    ref = np.array([R_D, 0.0, 0.0, 0.0])

    def update(t, z, rho, params):
        return np.array(servo.vector_field(tuple(z), rho[0], p, np), dtype=float)

    def output(t, z, rho, params):
        cf = form.evaluate(z[:4])
        e = np.asarray(cf.xi, dtype=float) - ref
        return np.array([c @ e[:3] + e[3], (-(c @ e[1:]) - cf.phi) / cf.gamma])

    beam_acc = lambda rho: smclab.BallBeam().vector_field((R_D, 0.0, 0.0, 0.0), rho, p, np)[3]  # noqa: E731
    rho_eq = brentq(beam_acc, -10.0, 10.0, xtol=1e-14)
    z_eq = [R_D, 0.0, 0.0, 0.0, rho_eq]
    plant = ct.linearize(ct.nlsys(update, output, inputs=1, outputs=2, states=5), z_eq, [rho_eq])
    gain = 1.0 / float(form.evaluate(np.array(z_eq[:4])).gamma)  # d rho / d relay there
    return plant[0, 0], plant[1, 0], gain


def _loop_by_python_control(tau, delay, pade_order):
    """The relay's loop, the law's whole output through the hold's delay (Pade), by ct.feedback."""
    to_sigma, to_law, gain = _plant_by_python_control(tau)
    hold = ct.tf(*ct.pade(delay, pade_order))
    return to_sigma * ct.feedback(hold, to_law, sign=1) * gain


@pytest.mark.parametrize("tau", [0.002, 0.02, 0.04])
def test_the_loop_is_the_closed_loops_linearisation_and_its_frequency_harmonic_balance(nb, tau):
    H = nb["loop_model"](tau, TS / 2)
    ref_delayed = _loop_by_python_control(tau, TS / 2, nb["pade_order"])
    for w in np.geomspace(1.0, 3.0 / TS, 7):
        assert H(1j * w) == pytest.approx(ref_delayed(1j * w), rel=1e-5)
    # harmonic balance on python-control's loop, solved by scipy: Im H(jw) = 0 with Re H < 0
    imag = lambda w: ref_delayed(1j * w).imag  # noqa: E731
    w_star = nb["crossover"](H)
    root = brentq(imag, 0.5 * w_star, 1.5 * w_star, xtol=1e-12, rtol=1e-15)
    assert w_star == pytest.approx(root, rel=1e-6)
    assert np.real(ref_delayed(1j * root)) < 0
    # the exact delay's phase condition on the same loop: the Pade model is that close
    to_sigma, to_law, gain = _plant_by_python_control(tau)

    def exact_loop(w):
        hold = np.exp(-1j * w * TS / 2)
        return to_sigma(1j * w) * hold * gain / (1 - hold * to_law(1j * w))

    phase = lambda w: np.angle(exact_loop(w) / -1.0)  # noqa: E731
    exact = brentq(phase, 0.8 * w_star, 1.2 * w_star, xtol=1e-12)
    assert w_star == pytest.approx(exact, rel=1e-4)


def test_the_implicit_sampled_loop_is_python_controls_feedback(nb):
    for tau in (0.01, 0.03):
        z, f = nb["sampled_loop_pole"](tau)
        A, B, C = nb["closed_loop"](tau)
        # the switching term sigma_k / Ts is the relay's output -sigma_k / Ts: feedback of gain 1/Ts
        loop = ct.feedback(ct.c2d(ct.ss(A, B, C, 0.0), TS, "zoh"), 1.0 / TS)
        poles = ct.poles(loop)
        top = poles[np.argmax(np.abs(poles))]
        assert z == pytest.approx(abs(top), rel=1e-9)
        assert f == pytest.approx(abs(np.angle(top)) / (2 * np.pi * TS), rel=1e-6)


def test_python_controls_intersection_agrees_with_the_crossover_and_the_relays_amplitude(nb):
    tau = 0.01
    H = nb["loop_model"](tau, TS / 2)
    Hn = nb["loop_model"](tau, TS / 2, time_unit=tau)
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
