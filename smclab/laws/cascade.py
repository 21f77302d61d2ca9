r"""Case 1 of thesis Section 4.2: integral sliding mode on the cascaded form (4.7).

A plant in the cascaded form (4.7), without its disturbances,

.. math::
    \dot x_1 = x_2,\quad \dot x_2 = f_1(x),\quad \dot x_3 = x_4,\quad
    \dot x_4 = f_2(x) + b(x)\rho,

is written in the coordinates (4.14),

.. math::
    e_1 = x_1,\quad e_2 = x_2,\quad e_3 = f_1,\quad
    e_4 = \frac{\partial f_1}{\partial x_1}x_2 + \frac{\partial f_1}{\partial x_2}f_1
          + \frac{\partial f_1}{\partial x_3}x_4 ,

which are the output ``y = x1`` and its first three time derivatives when
``f1`` does not depend on ``x4`` (then ``e4`` carries no input). Their last
derivative is

.. math::
    \dot e_4 = F(x) + a(x)\rho, \qquad a = \frac{\partial f_1}{\partial x_3}\,b,
    \qquad F = L_f e_4 = \frac{\partial f_1}{\partial x_3} f_2 + F_\text{rest},

where ``F_rest`` collects the time derivatives of the partial derivatives of
``f1`` (for the ball and beam ``F_rest = (d/dt df1/dx3) x4 = (g/T4) x4^2 sin x3``).

Derived here (and checked with sympy in ``tests/test_cascade.py``): with
``rho0 = -k . e`` (4.15), ``sigma = c1 e1 + c2 e2 + c3 e3 + e4 + z`` (4.16),

.. math::
    \dot z = -(c_1 e_2 + c_2 e_3 + c_3 e_4 + \rho_0),\quad z(0) = -\sigma_0(0),\qquad
    \rho = \rho_0 + \frac{1}{a}\big(-F - (a - 1)\rho_0 - K\,\mathrm{sign}\,\sigma\big)

gives ``sigma(0) = 0``, ``sigma' = -K sign(sigma)`` and, on ``sigma = 0``,
``e4' = rho0``: the chain (4.24). The printed (4.17)-(4.20) differ:

* (4.18) ends with ``-(df1/dx3) rho0`` where ``-(df1/dx3) b rho0`` would be
  needed for ``sigma' = -K sign sigma``;
* (4.19) compensates only ``(df1/dx3) f2``, not ``F_rest``, and applies
  ``rho0`` unscaled, so that on the manifold ``e4' = F_rest + a rho0``, not
  the chain (4.24). For the ball and beam ``a = gamma < 0``: positive
  feedback for positive gains;
* (4.17) writes the product rule as ``d/dt(df1/dx1 x2) + df1/dx1 x2'``
  (counting ``df1/dx1 x2'`` twice) and ``(df1/dx3) f2'``, ``(df1/dx3) d3'``
  where ``(df1/dx3) f2``, ``(df1/dx3) d3`` belong.

The corrected law is the law of Case 2 (4.34) written in the coordinates
(4.14) instead of the Lie derivatives of ``y``; for the ball and beam
``e = xi``, ``F = phi``, ``a = gamma`` and the two cases coincide. The
printed variant is :class:`smclab.laws.printed.PrintedCascadeISMC`.

Usage::

    plant = smclab.BallBeam()
    c = gain_set("4.3").law_arguments()["c"]
    law = CascadeISMC(c=c, k0=place_gains([-1, -1.5, -2, -2.5]), K=5, reference=0.22)
    res = smclab.simulate(plant, law, x0, 10.0, controller_model=CascadeModel(plant))

The derivation takes sympy about 1.6 s; it is done once per process for each
set of equations (:attr:`Model.equations <smclab.models.base.Model.equations>`),
so later ``CascadeModel`` objects of the same plant, whatever its parameters, are
built at once.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
import sympy as sp

from ..normal_form import CanonicalForm, CanonicalModel, DerivedForm, lie_derivative
from .ismc import ISMC

__all__ = ["CascadeForm", "CascadeModel", "CascadeISMC"]

_DERIVATIONS = {}  # Model.equations -> the Case-1 derivation of those equations

#: What :meth:`CascadeForm.evaluate` puts in :attr:`CanonicalForm.extras`.
EXTRAS = ("f1_x3", "f2", "b", "F_rest")


def _derive(model):
    """The coordinates (4.14), ``F``, ``a`` and the pieces of ``F``, checked against (4.7)."""
    sym = model.symbolic
    x, f, g = sym.x, sym.f, sym.g
    name = type(model).__name__
    if len(x) != 4:
        raise ValueError(f"CascadeForm: {name} has {len(x)} states; (4.7) has 4")
    x1, x2, x3, x4 = x
    checks = [
        (f[0] - x2, "x1' = x2"),
        (f[2] - x4, "x3' = x4"),
        (g[0], "x1' free of rho"),
        (g[1], "x2' free of rho"),
        (g[2], "x3' free of rho"),
    ]
    for expr, what in checks:
        if sp.simplify(expr) != 0:
            raise ValueError(f"CascadeForm: {name} is not in the cascaded form (4.7): needs {what}")
    f1, f2, b = f[1], f[3], g[3]
    if sp.simplify(sp.diff(f1, x4)) != 0:
        raise ValueError(
            f"CascadeForm: f1 of {name} depends on x4, so e4 of (4.14) "
            "would not be the third derivative of x1"
        )
    f1_x3 = sp.diff(f1, x3)
    if sp.simplify(f1_x3) == 0:
        raise ValueError(f"CascadeForm: df1/dx3 = 0 for {name} (Assumption 4.3 fails)")
    e4 = sp.diff(f1, x1) * x2 + sp.diff(f1, x2) * f1 + f1_x3 * x4
    F = sp.simplify(lie_derivative(e4, f, x))
    d = {
        "f1": f1,
        "f2": f2,
        "b": b,
        "e": [x1, x2, f1, e4],
        "f1_x3": f1_x3,
        "F": F,
        "a": sp.simplify(lie_derivative(e4, g, x)),
        "F_rest": sp.simplify(F - f1_x3 * f2),
    }
    exprs = [*d["e"], d["F"], d["a"], f1_x3, f2, b, d["F_rest"]]
    free = set().union(*(sp.sympify(e).free_symbols for e in exprs)) - set(x)
    d["params"] = tuple(sorted(free, key=lambda s: s.name))
    d["fn"] = sp.lambdify((x, d["params"]), exprs, modules="numpy", cse=True)
    return d


class CascadeForm(DerivedForm):
    """The Case-1 coordinates (4.14) of a plant in the cascaded form (4.7).

    Parameters
    ----------
    model : Model
        A four-state plant whose vector field is ``(x2, f1(x), x4, f2(x) +
        b(x) rho)`` with ``f1`` independent of ``x4`` and ``df1/dx3`` not
        identically zero (Assumption 4.3). Its symbolic form is used.

    Attributes
    ----------
    relative_degree : int
        4, the length of ``e``.
    extras_names : tuple of str
        ``("f1_x3", "f2", "b", "F_rest")``, the pieces of ``F`` that
        :meth:`evaluate` supplies besides ``(e, F, a)``.
    f1, f2, b : sympy.Expr
    e_expr : list of sympy.Expr
        ``e1..e4`` of (4.14).
    F_expr, a_expr, F_rest_expr, f1_x3_expr : sympy.Expr

    Raises
    ------
    ValueError
        If the model is not in the form (4.7), naming the row that is not.
    """

    relative_degree = 4
    extras_names = EXTRAS

    _cache = _DERIVATIONS

    @staticmethod
    def _derive(model):
        return _derive(model)

    def _bind(self, d):
        self.f1, self.f2, self.b, self.e_expr = d["f1"], d["f2"], d["b"], d["e"]
        self.f1_x3_expr, self.F_expr, self.a_expr = d["f1_x3"], d["F"], d["a"]
        self.F_rest_expr = d["F_rest"]

    def _values(self, x):
        x = np.asarray(x, dtype=float)
        runs = x.shape[1:]
        vals = [
            np.asarray(v, dtype=float) + np.zeros(runs) for v in self._fn(x, self._param_values)
        ]
        return np.array(vals[:4]), vals[4:]

    def evaluate(self, x):
        """The form at state(s) ``x``: ``CanonicalForm(e, F, a, extras, x)``.

        ``e4' = F + a rho``; ``extras`` holds ``f1_x3`` (``df1/dx3``), ``f2``
        and ``b`` (the last row of (4.7)) and ``F_rest = F - (df1/dx3) f2``,
        what (4.19) leaves uncompensated.

        Parameters
        ----------
        x : array_like
            Shape ``(4,)`` or ``(4, N)``.

        Returns
        -------
        CanonicalForm
        """
        e, (F, a, *pieces) = self._values(x)
        return CanonicalForm(
            e, F, a, MappingProxyType(dict(zip(EXTRAS, pieces))), np.asarray(x, dtype=float)
        )

    def e(self, x):
        """The coordinates (4.14) at state(s) ``x``."""
        return self._values(x)[0]

    def __repr__(self):
        return f"CascadeForm({type(self.model).__name__})"


class CascadeModel(CanonicalModel):
    """A plant seen through its Case-1 coordinates, to pass as ``controller_model``.

    :func:`smclab.simulate` evaluates ``controller_model.normal_form`` at
    every sample; here that is the :class:`CascadeForm` of the plant, so a
    law receives ``e`` of (4.14) as ``xi``, ``F`` as ``phi`` and ``a`` as
    ``gamma``, and the pieces of ``F`` in ``extras``.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (nominal parameters).
    """

    def __init__(self, model):
        self.model = model
        self.normal_form = CascadeForm(model)

    @property
    def params(self):
        return self.model.params

    def take(self, index):
        """The form of runs ``index`` of a batch (see :meth:`Model.take`)."""
        model = self.model.take(index)
        return self if model is self.model else CascadeModel(model)

    def __repr__(self):
        return f"CascadeModel({self.model!r})"


class CascadeISMC(ISMC):
    r"""Case-1 integral sliding mode (4.13)-(4.16), corrected, on ``(e, F, a)``.

    .. math::
        \rho_0 &= -k_1 e_1 - k_2 e_2 - k_3 e_3 - k_4 e_4, \qquad
        \sigma = c_1 e_1 + c_2 e_2 + c_3 e_3 + e_4 + z, \\
        \dot z &= -(c_1 e_2 + c_2 e_3 + c_3 e_4 + \rho_0), \qquad z(0) = -\sigma_0(0), \\
        \rho &= \rho_0 + \frac{1}{a}\left(-F - (a - 1)\rho_0 + r_d^{(4)}
               - K\,\mathrm{sign}\,\sigma\right)

    Use it with ``controller_model=CascadeModel(plant)``. Then
    ``sigma' = -K sign(sigma) + a delta`` for a matched input disturbance
    ``delta`` and, on the manifold, ``e4' = rho0`` (4.24). With
    disturbances ``d1, d2`` in (4.7) and ``f1 = f1(x3)``,
    ``sigma' = -K sign(sigma) + c1 d1 + c2 d2 + (df1/dx3) d3``, the bound
    under (4.23); when ``f1`` depends on ``x1`` or ``x2`` further terms in
    ``d1, d2`` appear.

    Parameters
    ----------
    c, k0, K, reference, strict
        As for :class:`~smclab.laws.ismc.ISMC`.

    Notes
    -----
    On the Case-1 form, whose ``(e, F, a)`` take the places of ``(xi, phi,
    gamma)``, this is :class:`~smclab.laws.ismc.ISMC`'s law term by term;
    the class exists to name it. The thesis' (4.18)-(4.20) is
    :class:`smclab.laws.printed.PrintedCascadeISMC`; the module docstring
    lists the differences.
    """

    name = "ISMC case 1"
