"""References and disturbances as data: tables from one array call, one Sinusoid for both."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import smclab
from smclab import disturbances, reference
from smclab.gains import gain_set

T = np.linspace(0.0, 3.0, 301)


def test_a_sinusoid_tabulates_its_exact_derivatives_on_an_array_of_times():
    """Against sympy's derivatives of the printed formula, not the class's own scalar path."""
    A, w, offset, phase = 0.03, 0.5, 0.22, 0.4
    t = sp.Symbol("t")
    expr = offset + A * sp.sin(w * t + phase)
    table = reference.Sinusoid(A, w, offset, phase).derivatives(T, 4)
    assert table.shape == (5, T.size)
    for k in range(5):
        exact = sp.lambdify(t, sp.diff(expr, t, k) if k else expr, "numpy")(T)
        np.testing.assert_allclose(table[k], exact + np.zeros_like(T), rtol=1e-12, atol=1e-15)


def test_constant_and_piecewise_tables_hold_their_levels_and_zero_derivatives():
    table = reference.Constant(0.22).derivatives(T, 3)
    np.testing.assert_array_equal(table, np.vstack([np.full(T.size, 0.22), np.zeros((3, T.size))]))
    square = reference.Piecewise([0.0, 1.0, 2.0], [0.1, 0.3, -0.2])
    table = square.derivatives(np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.9]), 1)
    np.testing.assert_array_equal(table[0], [0.1, 0.1, 0.3, 0.3, -0.2, -0.2])
    np.testing.assert_array_equal(table[1], np.zeros(6))


def test_a_function_reference_tabulates_what_it_gives_at_each_time():
    ref = reference.as_reference(lambda t: 0.2 if t < 1.0 else 0.25)   # not vectorised
    table = ref.derivatives(T, 2)
    np.testing.assert_array_equal(table[0], np.where(T < 1.0, 0.2, 0.25))
    np.testing.assert_array_equal(table[1:], np.zeros((2, T.size)))


class _CountingConstant(reference.Constant):
    """A set point that counts the times it is asked for at one instant."""

    scalar_calls = 0

    def derivatives(self, t, n):
        if np.ndim(t) == 0:
            type(self).scalar_calls += 1
        return super().derivatives(t, n)


def test_the_compiled_run_asks_the_reference_for_no_single_sample():
    ref = _CountingConstant(0.22)
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=ref)
    res = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 1.0, Ts=1e-3, backend="numba")
    assert res.status.ok
    assert _CountingConstant.scalar_calls == 0
    smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 0.01, Ts=1e-3)
    assert _CountingConstant.scalar_calls == 12   # the numpy loop: initial state, 11 samples


def test_one_sinusoid_serves_as_reference_and_as_disturbance_in_both_backends():
    assert disturbances.Sinusoid is reference.Sinusoid is smclab.Sinusoid
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
    d = smclab.Sinusoid(0.3, 2.0, offset=0.1)
    runs = {b: smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 2.0, disturbance=d,
                               backend=b) for b in ("numpy", "numba")}
    np.testing.assert_array_equal(runs["numpy"].disturbance,
                                  0.1 + 0.3 * np.sin(2.0 * runs["numpy"].t))
    np.testing.assert_allclose(runs["numba"].disturbance, runs["numpy"].disturbance,
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(runs["numba"].x, runs["numpy"].x, rtol=0, atol=1e-9)


def test_a_sinusoid_with_one_value_per_run_is_refused_as_a_reference():
    d = smclab.Sinusoid(np.array([0.1, 0.2]), 1.0)
    with pytest.raises(ValueError, match=r"reference = Sinusoid\(amplitude=array.*one value "
                                         r"per run.*numbers"):
        gain_set("5.1", "FOSMC", "simulation").make_law(reference=d)


@pytest.mark.parametrize("name, value", [("omega", np.inf), ("amplitude", [[0.1]]),
                                         ("offset", "a")])
def test_a_sinusoid_names_the_value_it_refuses(name, value):
    args = {"amplitude": 0.1, "omega": 1.0, name: value}
    with pytest.raises(ValueError, match=f"Sinusoid: {name} = .* must be a finite number or a "
                                         "1-D array"):
        smclab.Sinusoid(**args)
