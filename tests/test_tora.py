"""TORA (Chapter 6, "flat underactuated systems"): the model against an Euler-Lagrange
derivation, its canonical form against a differentiation done here by hand, and ISMC
tracking on it."""

import numpy as np
import pytest
import sympy as sp

import smclab
from smclab.data import read_table
from smclab.models import Tora
from smclab.params import ToraParams
from helpers import euler_lagrange


@pytest.fixture(scope="module")
def tora():
    return Tora()


def test_tora_table_has_a_source_for_every_value():
    rows = read_table("tora_params.csv", required=("symbol", "value", "source"), numeric=("value",),
                      optional=("quantity", "unit"))
    assert {r["symbol"] for r in rows} == {"M", "m", "e", "I_p", "k", "tau_max"} and all(r["source"] for r in rows)
    limit = next(r for r in rows if r["symbol"] == "tau_max")
    assert limit["unit"] == "N m" and limit["source"].startswith("smclab choice")   # stated, not cited


def test_tora_is_the_euler_lagrange_equations(tora):
    """Cart x on a spring, proof mass at (x + e sin(theta), -e cos(theta)) in the plane."""
    sym = tora.symbolic
    P = ToraParams.symbols()
    x, dx, th, dth = sym.x
    ddx, ddth = sp.symbols("ddx ddth")
    vx, vy = dx + P.e * sp.cos(th) * dth, P.e * sp.sin(th) * dth      # proof mass velocity
    T = (sp.Rational(1, 2) * P.M * dx ** 2 + sp.Rational(1, 2) * P.m * (vx ** 2 + vy ** 2)
         + sp.Rational(1, 2) * P.I_p * dth ** 2)
    V = sp.Rational(1, 2) * P.k * x ** 2
    acc = euler_lagrange(T, V, (x, th), (dx, dth), (ddx, ddth), (0, sym.u))
    assert sp.simplify(sym.rhs[1] - acc[ddx]) == 0
    assert sp.simplify(sym.rhs[3] - acc[ddth]) == 0


def test_tora_canonical_form_against_a_differentiation_by_hand(tora):
    """y = x + c sin(theta), c = m e/(M + m): by the first line of the model,
    y'' = -k x/(M + m), so y''' = -k x'/(M + m) and y'''' = -k x''/(M + m); x'' is solved
    here from the two equations of motion, independently of smclab."""
    nf = tora.normal_form
    P = ToraParams.symbols()
    x, dx, th, dth = tora.symbolic.x
    tau, ddx, ddth = sp.symbols("tau ddx ddth")
    eqs = [(P.M + P.m) * ddx + P.m * P.e * (ddth * sp.cos(th) - dth ** 2 * sp.sin(th)) + P.k * x,
           P.m * P.e * sp.cos(th) * ddx + (P.I_p + P.m * P.e ** 2) * ddth - tau]
    sol = sp.solve(eqs, (ddx, ddth), dict=True)[0]
    y4 = -P.k * sol[ddx] / (P.M + P.m)
    assert nf.relative_degree == 4
    c = P.m * P.e / (P.M + P.m)
    by_hand = [x + c * sp.sin(th), dx + c * sp.cos(th) * dth, -P.k * x / (P.M + P.m), -P.k * dx / (P.M + P.m)]
    for derived, hand in zip(nf.xi_expr, by_hand):
        assert sp.simplify(derived - hand) == 0
    assert sp.simplify(nf.gamma_expr - sp.diff(y4, tau)) == 0
    assert sp.simplify(nf.phi_expr - y4.subs(tau, 0)) == 0


def test_tora_gamma_vanishes_only_with_the_proof_mass_sideways(tora):
    p = tora.params
    det0 = (p.M + p.m) * (p.I_p + p.m * p.e ** 2) - (p.m * p.e) ** 2
    gamma0 = p.k * p.m * p.e / ((p.M + p.m) * det0)
    assert float(tora.normal_form.gamma(np.zeros(4))) == pytest.approx(gamma0, rel=1e-12)
    assert abs(float(tora.normal_form.gamma(np.array([0, 0, np.pi / 2, 0])))) < 1e-12 * gamma0


def test_ismc_tracks_the_centre_of_mass_on_the_tora(tora):
    """ISMC (4.31)-(4.34) unchanged: sigma stays in the sampled band under a matched torque,
    and y follows the sinusoid to the nominal chain's accuracy."""
    ref = smclab.Sinusoid(0.002, 1.0)
    K, ts = 2.0, 1e-3
    law = smclab.ISMC.from_poles(c=(1.0, 1.0, 1.0), poles=[-2.0, -2.5, -3.0, -3.5], K=K, reference=ref)
    d = 1e-3                                                     # N m
    res = smclab.simulate(tora, law, [0.0, 0.0, 0.0, 0.0], 10.0, Ts=ts, disturbance=lambda t: d * np.sin(3 * t),
                          u_max=tora.params.tau_max)
    assert res.ok
    assert np.max(np.abs(res.u)) < 0.5 * tora.params.tau_max    # the limit of data/ never binds here
    gamma_max = float(np.max(tora.normal_form.gamma(res.x)))
    assert np.max(np.abs(res.sigma)) < 2 * ts * (K + gamma_max * d)
    late = res.t >= 7.0
    assert np.max(np.abs(res.y - res.reference)[late]) < 2e-5   # 1 % of the amplitude
