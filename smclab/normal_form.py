"""Input-output (controllable canonical) form of a model by Lie derivatives.

For ``x' = f(x) + g(x) u`` and output ``y = h(x)`` of relative degree ``r``,
(4.9)-(4.12) give the phase variables ``xi_i = y^(i-1) = L_f^(i-1) h`` and

    xi_r' = y^(r) = phi(x) + gamma(x) u,   phi = L_f^r h,  gamma = L_g L_f^(r-1) h.

The derivation is symbolic (sympy), with the model's parameters as symbols so
that the expressions can be read and compared with the thesis; the numeric
functions are generated from it once and take the parameter values at call
time, so they also work on a batch of perturbed parameter sets.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp

__all__ = ["NormalForm", "lie_derivative"]


def lie_derivative(expr, field, x):
    """``L_field expr = (d expr / dx) field`` for sympy ``expr`` and column ``field``."""
    return sum((sp.diff(expr, xi) * fi for xi, fi in zip(x, field)), sp.Integer(0))


_DERIVATIONS = {}   # model.structure -> derivation; values are bound per model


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
        raise ValueError(f"{type(model).__name__}: the input does not reach the output "
                         f"{sym.h} within {len(x)} derivatives (no relative degree)")
    r = i + 1
    phi = sp.simplify(lie_derivative(lf[r - 1], f, x))
    exprs = [*lf[:r], phi, lg]
    free = set().union(*(sp.sympify(e).free_symbols for e in exprs)) - set(x)
    params = tuple(sorted(free, key=lambda s: s.name))
    fn = sp.lambdify((x, params), exprs, modules="numpy", cse=True)
    return {"r": r, "xi": lf[:r], "phi": phi, "gamma": lg, "params": params, "fn": fn}


class NormalForm:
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

    Raises
    ------
    ValueError
        If the output's relative degree exceeds the number of states (the
        input never reaches it).
    """

    def __init__(self, model):
        self.model = model
        key = model.structure
        if key not in _DERIVATIONS:
            _DERIVATIONS[key] = _derive(model)
        d = _DERIVATIONS[key]
        self.relative_degree = d["r"]
        self.xi_expr, self.phi_expr, self.gamma_expr = d["xi"], d["phi"], d["gamma"]
        self.param_symbols = d["params"]
        self._fn = d["fn"]

    # -- numeric -----------------------------------------------------------------
    @cached_property
    def _param_values(self):
        p = self.model.params
        return tuple(getattr(p, s.name) for s in self.param_symbols)

    def evaluate(self, x):
        """``(xi, phi, gamma)`` at state(s) ``x`` in one pass.

        Parameters
        ----------
        x : array_like
            Shape ``(n,)`` or ``(n, N)``.

        Returns
        -------
        xi : ndarray
            Shape ``(r,)`` or ``(r, N)``.
        phi, gamma : float or ndarray
            Scalars or shape ``(N,)``.
        """
        x = np.asarray(x, dtype=float)
        values = self._fn(x, self._param_values)
        r = self.relative_degree
        runs = x.shape[1:]
        try:
            xi = np.array(values[:r], dtype=float)
        except ValueError:   # a component that does not depend on x is a scalar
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
        return xi, phi, gamma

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
        return (f"NormalForm({type(self.model).__name__}, "
                f"relative_degree={self.relative_degree})")
