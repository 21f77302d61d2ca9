"""The shared checks of tests/helpers.py, on cases whose answer is known without them."""

import numpy as np
import pytest
import sympy as sp

from helpers import assert_below_bounds, euler_lagrange, routh_hurwitz


@pytest.mark.parametrize(("coeffs", "hurwitz"), [
    ([1, 3], True),                  # s + 3
    ([1, -3], False),
    ([1, 2, 3, 5], True),            # s^3 + a2 s^2 + a1 s + a0: Hurwitz iff all > 0 and a2 a1 > a0
    ([1, 2, 3, 6], False),           # a2 a1 = a0: roots +-j sqrt(3)
    ([1, 2, 3, 7], False),
    ([1, 1, 1, 1], False),           # (s + 1)(s^2 + 1)
    ([1, 0, 1], False),              # s^2 + 1
    ([1, 3, 2, 0], False),           # s (s + 1)(s + 2): a root at the origin
    ([-1, -3, -2], True),            # -(s + 1)(s + 2): the sign of the polynomial does not matter
    ([1, 4, 6, 4, 1], True),         # (s + 1)^4
    ([1, 2, 3, 4, 5], False),        # two roots in the right half-plane
])
def test_routh_hurwitz_on_known_polynomials(coeffs, hurwitz):
    assert routh_hurwitz(coeffs) is hurwitz


def test_routh_hurwitz_agrees_with_the_roots_it_was_built_from():
    rng = np.random.default_rng(7)
    verdicts = []
    for _ in range(300):
        n_real, n_pairs = rng.integers(0, 4), rng.integers(0, 3)
        if n_real + n_pairs == 0:
            continue
        re = rng.uniform(0.1, 3, n_real + n_pairs) * rng.choice([-1, 1], n_real + n_pairs, p=[0.8, 0.2])
        im = rng.uniform(0.1, 3, n_pairs)
        roots = np.concatenate([re[:n_real], re[n_real:] + 1j * im, re[n_real:] - 1j * im])
        expected = bool(np.all(roots.real < 0))
        assert routh_hurwitz(np.real(np.poly(roots))) is expected, roots
        verdicts.append(expected)
    assert 0.2 < np.mean(verdicts) < 0.8, "both verdicts are exercised"


def test_euler_lagrange_gives_the_forced_oscillator_and_the_pendulum():
    x, dx, ddx, m, k, F = sp.symbols("x dx ddx m k F", positive=True)
    acc = euler_lagrange(m * dx**2 / 2, k * x**2 / 2, (x,), (dx,), (ddx,), (F,))
    assert sp.simplify(acc[ddx] - (F - k * x) / m) == 0
    th, dth, ddth, l, g, tau = sp.symbols("theta dtheta ddtheta l g tau", positive=True)
    acc = euler_lagrange(m * l**2 * dth**2 / 2, -m * g * l * sp.cos(th), (th,), (dth,), (ddth,), (tau,))
    assert sp.simplify(acc[ddth] - (tau / (m * l**2) - g / l * sp.sin(th))) == 0


def test_assert_below_bounds_passes_only_on_finite_values_below_their_bounds():
    assert_below_bounds([1.0, 2.0], {"a": [1.5, 2.0], "b": [3.0, 3.0]})
    for measured, bounds, message in [
        ([1.0, 2.0], {"a": [None, None]}, "null"),         # every bound missing
        ([1.0, None], {"a": [2.0, 2.0]}, "null"),          # a run that never converged
        ([1.0, 2.5], {"a": [2.0, 2.0]}, "exceeded at \\[1\\]"),
        ([1.0, 2.0], {"a": [2.0]}, "1 values for 2 measured"),
        ([1.0, 2.0], {}, "no bounds"),
        ([], {"a": []}, "measured"),
    ]:
        with pytest.raises(AssertionError, match=message):
            assert_below_bounds(measured, bounds)
