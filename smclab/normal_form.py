"""Input-output (controllable canonical) form of a model by Lie derivatives.

For ``x' = f(x) + g(x) u`` and output ``y = h(x)`` of relative degree ``r``,
(4.9)-(4.12) give the phase variables ``xi_i = y^(i-1) = L_f^(i-1) h`` and

    xi_r' = y^(r) = phi(x) + gamma(x) u,   phi = L_f^r h,  gamma = L_g L_f^(r-1) h.

The derivation is symbolic (sympy), with the model's parameters as symbols so
that the expressions can be read and compared with the thesis; the numeric
functions are generated from it once and take the parameter values at call
time, so they also work on a batch of perturbed parameter sets. A derivation
is done once per process for each set of equations (:attr:`Model.equations
<smclab.models.base.Model.equations>`): every model with the same vector
field and output shares it, whatever its parameter values.

What the laws receive at each sample is one :class:`CanonicalForm`, from this
form or from another one with the same interface (the Case-1 coordinates of
:mod:`smclab.laws.cascade`); what :func:`smclab.simulate` accepts as the
controller's model is a :class:`CanonicalModel`.
"""

from __future__ import annotations

from functools import cached_property
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
import sympy as sp

__all__ = [
    "CanonicalForm",
    "CanonicalModel",
    "DerivedForm",
    "NormalForm",
    "derived",
    "lie_derivative",
]

NO_EXTRAS = MappingProxyType({})


class CanonicalForm(NamedTuple):
    """The canonical form (5.3) at some state(s): what a law acts on.

    ``xi_1' = xi_2, ..., xi_r' = phi + gamma (rho + Delta)``.

    Attributes
    ----------
    xi : ndarray
        Phase variables, shape ``(r,)`` or ``(r, N)``.
    phi, gamma : ndarray
        Drift and input gain of ``xi_r``, one per run.
    extras : mapping of str -> ndarray
        Further pieces a form supplies for laws that need them (empty for the
        input-output form; the Case-1 form's ``f1_x3, f2, b, F_rest``).
    x : ndarray or None
        The (measured) plant state the form was evaluated at, shape ``(n,)``
        or ``(n, N)``, for laws that feed back the state itself (LQR, partial
        feedback linearisation); None when a form is built by hand without one.
    """

    xi: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    extras: MappingProxyType = NO_EXTRAS
    x: np.ndarray | None = None


class CanonicalModel:
    """What a controller's model provides: its canonical form.

    :class:`~smclab.models.base.Model` and
    :class:`~smclab.laws.cascade.CascadeModel` are the two kinds;
    :func:`smclab.simulate` accepts either as ``controller_model``.
    Subclasses provide

    * ``normal_form``: an object with ``relative_degree``, ``extras_names``
      (the keys of :attr:`CanonicalForm.extras`), ``model`` and
      ``evaluate(x) -> CanonicalForm``;
    * ``params``: the parameter set the form is evaluated with;
    * :meth:`take`.
    """

    normal_form = None
    params = None

    def take(self, index):
        """The model restricted to runs ``index`` of a batch (itself if nothing is per run)."""
        raise NotImplementedError


def lie_derivative(expr, field, x):
    """``L_field expr = (d expr / dx) field`` for sympy ``expr`` and column ``field``.

    Parameters
    ----------
    expr : sympy.Expr
        A function of the state.
    field : sequence of sympy.Expr
        The vector field, one entry per state.
    x : sequence of sympy.Symbol
        The state's symbols, in the order of `field`.

    Returns
    -------
    sympy.Expr
        The Lie derivative (not simplified).
    """
    return sum((sp.diff(expr, xi) * fi for xi, fi in zip(x, field)), sp.Integer(0))


_DERIVATIONS = {}  # Model.equations -> derivation; parameter values are bound per model


def derived(cache, model, derive):
    """``derive(model)``, computed once per set of equations and kept in `cache`.

    Models with equal :attr:`~smclab.models.base.Model.equations` (the same
    plant with other parameter values, a batch's runs) share one symbolic
    derivation; the parameter values are bound per model afterwards.

    Parameters
    ----------
    cache : dict
        ``Model.equations -> derivation``, one per kind of derivation.
    model : Model
        The model whose equations are derived.
    derive : callable
        ``derive(model) -> derivation``.

    Returns
    -------
    object
        The derivation.
    """
    key = model.equations
    if key not in cache:
        cache[key] = derive(model)
    return cache[key]


class DerivedForm:
    """What :class:`NormalForm` and :class:`~smclab.laws.cascade.CascadeForm` share.

    A subclass names its cache (``_cache``) and its derivation (``_derive``,
    a dict with at least ``"params"``, the parameter symbols, and ``"fn"``,
    the numeric function of the state and the parameter values) and takes
    what it keeps of the derivation in :meth:`_bind`.

    Parameters
    ----------
    model : Model
        The plant whose symbolic form is derived.
    """

    _cache: dict = {}

    def __init__(self, model):
        self.model = model
        d = derived(self._cache, model, type(self)._derive)
        self.param_symbols = d["params"]
        self._fn = d["fn"]
        self._bind(d)

    @staticmethod
    def _derive(model):
        raise NotImplementedError

    def _bind(self, d):
        """Keep what the form needs of the derivation `d` (its expressions)."""

    @cached_property
    def _param_values(self):
        p = self.model.params
        return tuple(getattr(p, s.name) for s in self.param_symbols)


def _derive(model):
    """Relative degree, xi, phi, gamma by Lie derivatives, and a numpy function."""
    sym = model.symbolic
    x, f, g = sym.x, sym.f, sym.g
    lf = [sym.h]
    for i in range(len(x)):
        lg = sp.simplify(lie_derivative(lf[i], g, x))
        if lg != 0:
            break
        lf.append(sp.simplify(lie_derivative(lf[i], f, x)))
    else:
        raise ValueError(
            f"{type(model).__name__}: the input does not reach the output "
            f"{sym.h} within {len(x)} derivatives (no relative degree)"
        )
    r = i + 1
    phi = sp.simplify(lie_derivative(lf[r - 1], f, x))
    exprs = [*lf[:r], phi, lg]
    free = set().union(*(sp.sympify(e).free_symbols for e in exprs)) - set(x)
    params = tuple(sorted(free, key=lambda s: s.name))
    fn = sp.lambdify((x, params), exprs, modules="numpy", cse=True)
    return {"r": r, "xi": lf[:r], "phi": phi, "gamma": lg, "params": params, "fn": fn}


class NormalForm(DerivedForm):
    """Canonical form of a :class:`~smclab.models.base.Model` for its output.

    Parameters
    ----------
    model : Model
        The plant; its :attr:`~smclab.models.base.Model.symbolic` form is
        differentiated.

    Attributes
    ----------
    relative_degree : int
    xi_expr : list of sympy.Expr
        ``y, y', ..., y^(r-1)`` as functions of the state.
    phi_expr, gamma_expr : sympy.Expr
    param_symbols : tuple of sympy.Symbol
        Parameters the expressions depend on.

    extras_names : tuple
        Empty: this form supplies nothing beyond ``xi, phi, gamma``.

    Raises
    ------
    ValueError
        If the output's relative degree exceeds the number of states (the
        input never reaches it).
    """

    extras_names = ()

    _cache = _DERIVATIONS

    @staticmethod
    def _derive(model):
        return _derive(model)

    def _bind(self, d):
        self.relative_degree = d["r"]
        self.xi_expr, self.phi_expr, self.gamma_expr = d["xi"], d["phi"], d["gamma"]

    # -- numeric -----------------------------------------------------------------

    def evaluate(self, x):
        """The canonical form at state(s) ``x``, in one pass.

        Parameters
        ----------
        x : array_like
            Shape ``(n,)`` or ``(n, N)``.

        Returns
        -------
        CanonicalForm
            ``xi`` of shape ``(r,)`` or ``(r, N)``; ``phi``, ``gamma`` scalars
            or of shape ``(N,)``; no extras; ``x`` the state it was evaluated at.
        """
        x = np.asarray(x, dtype=float)
        values = self._fn(x, self._param_values)
        r = self.relative_degree
        runs = x.shape[1:]
        try:
            xi = np.array(values[:r], dtype=float)
        except ValueError:  # a component that does not depend on x is a scalar
            xi = None
        if xi is None or xi.shape[1:] != runs:
            xi = np.empty((r,) + runs)
            for i in range(r):
                xi[i] = values[i]
        phi, gamma = values[r], values[r + 1]
        if np.shape(phi) != runs:
            phi = phi + np.zeros(runs)
        if np.shape(gamma) != runs:
            gamma = gamma + np.zeros(runs)
        return CanonicalForm(xi, phi, gamma, x=x)

    def xi(self, x):
        """Phase variables ``xi = (y, y', ..., y^(r-1))`` (4.48)."""
        return self.evaluate(x)[0]

    def phi(self, x):
        """Drift of the last phase variable, ``phi = L_f^r h``."""
        return self.evaluate(x)[1]

    def gamma(self, x):
        """Input gain of the last phase variable, ``gamma = L_g L_f^(r-1) h``."""
        return self.evaluate(x)[2]

    # -- symbolic ----------------------------------------------------------------
    def output_derivatives(self):
        """``[y, y', ..., y^(r)]`` as sympy expressions, the last one with the input."""
        u = self.model.symbolic.u
        return [*self.xi_expr, self.phi_expr + self.gamma_expr * u]

    def __repr__(self):
        return f"NormalForm({type(self.model).__name__}, relative_degree={self.relative_degree})"
