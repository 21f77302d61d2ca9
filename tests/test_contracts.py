"""The implementer's contracts of laws/base.py and models/base.py: a new law and a new plant,
each a few lines in this file, run on both backends and in a sweep with nothing written for
them elsewhere; and every law of smclab.laws rebuilds itself from what it says it takes.

The anchors are outside the code: the plant's canonical form against a derivation by hand,
and the law's boundary layer against its steady state, sigma = eps gamma d / K (inside the
layer sigma' = -(K / eps) sigma + gamma d, whose rest point that is).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pytest
import sympy as sp

import smclab
from smclab import validation
from smclab.laws import base
from smclab.laws.base import LawKernel, SurfaceLaw
from smclab.laws.common import surface
from smclab.models.base import Constraint, Model
from smclab.params import ParameterSet


# -- a new plant: params, vector field, output, a constraint ---------------------------------
@dataclass(frozen=True)
class SpringParams(ParameterSet):
    """A mass on a hardening spring with viscous damping (illustrative values, no table)."""

    m: float = 0.5
    k: float = 2.0
    k3: float = 4.0
    b: float = 0.3

    @classmethod
    def from_table(cls, name=None):
        return cls()


class HardeningSpring(Model):
    state_names, state_units, input_name, params_class = ("x", "v"), ("m", "m/s"), "F", SpringParams

    def vector_field(self, x, u, p, ns):
        return (x[1], (u - p.k * x[0] - p.k3 * x[0] ** 3 - p.b * x[1]) / p.m)

    def output(self, x, p=None, ns=np):
        return x[0]

    @cached_property
    def constraints(self):
        return (Constraint.symmetric("mass on its rail", "|x| < 2 m", "x", "m", 0, 2.0),)


# -- a new law: a kernel, its gains, its name ------------------------------------------------
def boundary_layer_control(c, K, eps, e, r_n, phi, gamma):
    """FOSMC with sign(sigma) replaced by sat(sigma / eps) (Slotine's boundary layer)."""
    sigma, known = surface(c, e)
    saturated = np.minimum(np.maximum(sigma / eps, -1.0), 1.0)
    return (-known - phi + r_n - K * saturated) / gamma, sigma


class BoundaryLayerSMC(SurfaceLaw):
    name = "boundary-layer SMC"

    def __init__(self, c, K, eps, reference=0.0, strict=True):
        super().__init__(c, reference, strict)
        self.K, self.eps = validation.scalar(self.name, "K", K), validation.scalar(self.name, "eps", eps)

    def gain_arguments(self):
        return {"c": self.c, "K": self.K, "eps": self.eps}

    def kernel(self):
        return LawKernel(boundary_layer_control, (self.c, self.K, self.eps))


R, D, EPS = 0.3, 0.5, 0.05          # set point (m), constant matched force (N), layer width


def _law(K=2.0):
    return BoundaryLayerSMC(c=(5.0,), K=K, eps=EPS, reference=R)


def test_the_new_plant_has_the_canonical_form_derived_by_hand():
    plant = HardeningSpring()
    nf = plant.normal_form
    x, v = plant.equations[0]
    m, k, k3, b = (sp.Symbol(n, real=True) for n in ("m", "k", "k3", "b"))
    sym = dict(zip((s.name for s in nf.param_symbols), nf.param_symbols))
    by_hand = (-k * x - k3 * x**3 - b * v) / m
    assert nf.relative_degree == 2
    assert sp.simplify(nf.phi_expr - by_hand.subs({s: sym[s.name] for s in (m, k, k3, b)})) == 0
    assert sp.simplify(nf.gamma_expr - 1 / sym["m"]) == 0


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_the_new_law_on_the_new_plant_rests_where_its_boundary_layer_says(backend):
    plant = HardeningSpring()
    res = smclab.simulate(plant, _law(), [0.0, 0.0], 4.0, Ts=1e-3, disturbance=D, backend=backend)
    assert res.status.ok
    gamma = 1 / plant.params.m
    assert res.sigma[-1] == pytest.approx(EPS * gamma * D / 2.0, rel=1e-6)     # K = 2
    assert res.y[-1] == pytest.approx(R + res.sigma[-1] / 5.0, rel=1e-6)       # e1 = sigma / c1
    with pytest.raises(ValueError, match="mass on its rail violated"):
        smclab.simulate(plant, _law(), [2.5, 0.0], 0.1, backend=backend)


def test_both_backends_run_the_new_pair_alike_and_a_sweep_measures_it():
    """The loop is continuous (a saturation, not a sign): the backends agree to round-off. The
    sweep over the law's K and the plant's k3 (each run's own controller model) rests where the
    layer says, k3 or not, and its numbers are those of single simulate calls."""
    plant = HardeningSpring()
    X0 = np.array([[0.0, -0.4, 0.8], [0.0, 1.0, 0.0]])
    a, b = (smclab.simulate(plant, _law(), X0, 4.0, disturbance=D, backend=k) for k in ("numpy", "numba"))
    assert np.max(np.abs(a.x - b.x)) < 1e-9 and np.max(np.abs(a.u - b.u)) < 1e-9
    Ks = [2.0, 4.0]
    ds = smclab.sweep(plant, _law(), grid={"K": Ks, "k3": [1.0, 4.0]}, x0=[0.0, 0.0], t_final=4.0,
                      disturbance=D, controller_model="plant", scheduler="synchronous", progress=False)
    assert ds.attrs["backend"] == "numba" and set(ds.status.values.ravel()) == {"ok"}
    expected = EPS * D / (plant.params.m * np.array(Ks))
    np.testing.assert_allclose(ds.max_abs_sigma.isel(draw=0).values, expected[:, None] * [1, 1], rtol=1e-4)
    single = smclab.simulate(HardeningSpring(SpringParams(k3=1.0)), _law().with_gains(K=4.0), [0.0, 0.0], 4.0,
                             disturbance=D, backend="numba")
    window = single.t >= single.t[-1] - 0.4
    assert float(ds.max_abs_sigma.sel(K=4.0, k3=1.0).squeeze()) == np.max(np.abs(single.sigma[window]))


# -- every law rebuilds from its gain_arguments() and settings() ----------------------------
def _examples():
    """One instance of every law class of smclab.laws (a class without one fails the test)."""
    from smclab.laws import printed
    from smclab.laws.adaptive import AdaptiveISMC
    from smclab.laws.antiwindup import AntiWindupISMC
    from smclab.laws.terminal_ismc import TerminalISMC

    c, k0 = (1.2, 1.2, 0.11), (24.0, 50.0, 35.0, 10.0)
    return [
        smclab.FOSMC(c=(80, 48, 24), K=50, reference=0.22),
        smclab.SuperTwisting(c=(80, 48, 14), k=(37, 0, 2, 0), omega0=0.3),
        smclab.SmoothSuperTwisting(c=(2.0,), k=(1.0, 2.0), mu=3, integrate_output=True),
        smclab.ISMC(c=c, k0=k0, K=5),
        smclab.FTSMC(c=(18, 10), alpha=0.45, beta=0.01, p=3, q=9, K=1, s_floor=1e-4),
        smclab.PolePlacement(k0=k0, reference=smclab.Sinusoid(0.02, 1.0, 0.22)),
        smclab.CascadeISMC(c=c, k0=k0, K=5, strict=False),
        AdaptiveISMC(c=c, k0=k0, K=5, K_min=1, K_max=10, rate=2.0, epsilon=0.01),
        AntiWindupISMC(c=c, k0=k0, K=5, u_max=10.0),
        TerminalISMC(c=c, k0=k0, K=5, alpha=0.9),
        printed.PrintedISMC(c=c, k0=k0, K=5),
        printed.PrintedCascadeISMC(c=c, k0=k0, K=5, b_in_z=True),
        printed.PrintedFOSMC(c=(80, 48, 24), K=50),
        printed.PrintedSuperTwisting(c=(80, 48, 14), k=(37, 0, 2, 0)),
        smclab.laws.ImplicitFOSMC(c=(80, 48, 24), K=50, reference=0.22, Ts=2e-3),
        smclab.laws.ImplicitISMC(c=c, k0=k0, K=5, Ts=1e-3),
        smclab.laws.ImplicitSuperTwisting(c=(80, 48, 14), k=(37, 0, 2, 0), omega0=0.3, Ts=1e-3),
    ]


def _law_classes(cls=base.Law):
    for sub in cls.__subclasses__():
        if sub.__module__.startswith("smclab.laws") and not sub.__name__.startswith("_"):
            yield sub
        yield from _law_classes(sub)


def test_every_law_rebuilds_from_what_it_says_it_takes():
    examples = _examples()
    missing = {c.__name__ for c in _law_classes() if c is not SurfaceLaw} - {
        type(law).__name__ for law in examples} - {"ISMCVariant"}
    assert not missing, f"no example of {sorted(missing)}: add one to _examples()"
    for law in examples:
        again = type(law)(**law.gain_arguments(), **law.settings())
        assert repr(again) == repr(law) and again.gains() == law.gains(), type(law).__name__
        assert again.settings().keys() == law.settings().keys()
        assert again.state_names == law.state_names
        changed = law.with_gains(**{next(iter(law.gains())): 0.5 * next(iter(law.gains().values()))})
        assert type(changed) is type(law) and changed.initial == law.initial
