"""Checks the tests share, written here independently of smclab (and of python-control),
so that a test can compare smclab against them. Each is tested in tests/test_helpers.py
against cases known from theory."""

import numpy as np
import sympy as sp


def routh_hurwitz(coeffs):
    """Whether every root of the polynomial lies in the open left half-plane, by Routh's criterion.

    `coeffs` are real, highest power first, leading one non-zero. A zero in the
    first column (a root on the imaginary axis, or a pair symmetric about the
    origin) means not Hurwitz.
    """
    a = [float(c) for c in coeffs]
    if a[0] == 0:
        raise ValueError(f"routh_hurwitz: the leading coefficient of {coeffs} is 0")
    if a[0] < 0:
        a = [-c for c in a]
    n = len(a)  # rows of the Routh array: degree + 1
    width = (n + 1) // 2
    rows = [a[0::2] + [0.0] * (width - len(a[0::2])), a[1::2] + [0.0] * (width - len(a[1::2]))]
    for _ in range(n - 2):
        r0, r1 = rows[-2], rows[-1]
        if r1[0] == 0:
            return False
        rows.append([(r1[0] * r0[i + 1] - r0[0] * r1[i + 1]) / r1[0] for i in range(width - 1)] + [0.0])
    return all(r[0] > 0 for r in rows[:n])


def euler_lagrange(T, V, q, dq, ddq, Q):
    """Accelerations solving d/dt dL/d(dq) - dL/dq = Q for L = T - V.

    `q`, `dq`, `ddq` are sympy symbols of the coordinates, velocities and
    accelerations, `Q` the generalised forces. Returns ``{ddq_i: expression}``.
    """
    Lag = T - V
    t = sp.Symbol("t")
    path = {qi: sp.Function(f"f{i}")(t) for i, qi in enumerate(q)}
    back = {}
    for i, qi in enumerate(q):
        back[path[qi].diff(t, 2)] = ddq[i]
        back[path[qi].diff(t)] = dq[i]
        back[path[qi]] = qi
    eqs = []
    for qi, dqi, Qi in zip(q, dq, Q):
        dL = sp.diff(Lag, dqi).subs(dict(zip(dq, [path[x].diff(t) for x in q])))
        dL = dL.subs(path)
        ddt = sp.diff(dL, t).subs(back)
        eqs.append(sp.Eq(ddt - sp.diff(Lag, qi), Qi))
    return sp.solve(eqs, ddq, dict=True)[0]


def assert_below_bounds(measured, bounds):
    """Each measured value is a number no larger than its bound.

    `measured` and each of `bounds` (``{name: sequence}``) come from a
    notebook's JSON, where an infinite or NaN value is written ``null``: a run
    that never converged, or a bound with no certificate, is a failure here,
    not a pass. There must be at least one bound.
    """
    assert bounds, "no bounds to check against"
    measured = _finite(measured, "measured")
    for name, bound in bounds.items():
        bound = _finite(bound, f"bound {name!r}")
        assert bound.shape == measured.shape, f"bound {name!r}: {bound.size} values for {measured.size} measured"
        over = np.flatnonzero(measured > bound)
        assert over.size == 0, f"bound {name!r} exceeded at {over.tolist()}: {measured[over]} > {bound[over]}"


def _finite(values, what):
    missing = [i for i, v in enumerate(values) if v is None]
    assert not missing, f"{what}: null (not finite) at {missing}"
    values = np.asarray(values, dtype=float)
    assert values.size and np.all(np.isfinite(values)), f"{what}: {values}"
    return values
