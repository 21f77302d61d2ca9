"""What the sliding-mode laws share.

Every law acts on the canonical form (5.3) of a plant of relative degree n,

    xi_1' = xi_2, ..., xi_n' = phi(x) + gamma(x) (rho + Delta),

through the tracking errors ``e_i = xi_i - r_d^(i-1)`` and knows nothing else
about the plant. A law is called at the controller's sample instants with
``(t, xi, phi, gamma)`` and returns the input, the sliding variable and the
derivatives of its internal states, which :meth:`Law.step` integrates over
one sample period (forward Euler, as a digital controller does).
"""

from __future__ import annotations

import copy
import numbers

import numpy as np

from ..reference import as_reference

__all__ = ["Law", "SurfaceLaw", "check_gains", "check_scalar", "hurwitz_roots"]


def check_gains(law, name, values, *, length=None, rule="positive"):
    """Validate a gain (or tuple of gains) and return it as a float array.

    Parameters
    ----------
    law : str
        Law name for the message.
    name : str
        Gain name for the message, e.g. ``"c"``.
    values : float or sequence of float
    length : int, optional
        Required number of entries.
    rule : {"positive", "nonnegative", "finite"}

    Raises
    ------
    ValueError
        Naming the law, the gain, the value and the rule broken.
    """
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"{law}: {name} = {values!r} must be a number or a sequence of "
                        "numbers") from None
    if arr.ndim != 1:
        raise ValueError(f"{law}: {name} = {values!r} must be a number or a 1-D sequence")
    if length is not None and arr.size != length:
        shown = tuple(values) if np.ndim(values) else values
        raise ValueError(f"{law}: {name} = {shown!r} must have "
                         f"{length} entries, has {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{law}: {name} = {values!r} must be finite")
    broken = {"positive": (arr <= 0, "must be positive"),
              "nonnegative": (arr < 0, "must be >= 0")}.get(rule)
    if broken is not None and np.any(broken[0]):
        i = int(np.argmax(broken[0]))
        where = f"{name}[{i}] = {arr[i]:g} {broken[1]} ({name} = {_fmt(arr)})" \
            if arr.size > 1 else f"{name} = {arr[0]:g} {broken[1]}"
        raise ValueError(f"{law}: {where}")
    return arr


def check_scalar(law, name, value, rule="positive"):
    """One gain as a float, validated like :func:`check_gains` (``length=1``)."""
    return float(check_gains(law, name, value, length=1, rule=rule)[0])


def hurwitz_roots(coeffs):
    """Roots of a polynomial (highest power first) and whether all have Re < 0.

    Uses python-control, so a notebook can show the same poles with its tools.
    """
    import control

    coeffs = np.asarray(coeffs, dtype=float)
    if coeffs.size == 1:
        return np.array([], dtype=complex), True
    roots = np.sort_complex(np.asarray(control.tf([1.0], coeffs).poles(), dtype=complex))
    return roots, bool(np.all(roots.real < 0))


def poly_string(coeffs, var="s"):
    """``s^3 + 24 s^2 + 48 s + 80`` from ``[1, 24, 48, 80]``."""
    n = len(coeffs) - 1
    terms = []
    for i, a in enumerate(coeffs):
        power = n - i
        mono = "" if power == 0 else var if power == 1 else f"{var}^{power}"
        coef = f"{a:g}"
        terms.append(mono if (coef == "1" and mono) else f"{coef} {mono}".strip())
    return " + ".join(terms).replace("+ -", "- ")


def _fmt(arr):
    return "(" + ", ".join(f"{v:g}" for v in arr) + ")"


class Law:
    """Base class of the control laws.

    Parameters
    ----------
    reference : float, callable or Reference, default 0
        The reference ``r_d(t)`` for the output.
    strict : bool, default True
        Refuse gains whose nominal closed loop is not Hurwitz. With
        ``strict=False`` such gains are accepted (and :attr:`is_hurwitz` is
        False), so that a printed gain set can be simulated to show what it
        does.
    """

    name = "law"
    state_names: tuple = ()

    def __init__(self, reference=0.0, strict=True):
        self.reference = as_reference(reference)
        self.strict = bool(strict)
        self.state = {}
        self.initial = {}      # internal states' starting values chosen by the user

    # -- to be provided by each law ----------------------------------------------
    @property
    def order(self) -> int:
        """Relative degree of the plant the gains are written for."""
        raise NotImplementedError

    def polynomial(self):
        """Characteristic polynomial (highest power first) of the nominal closed loop."""
        raise NotImplementedError

    def initial_state(self, e):
        """Internal states at the first sample, from the tracking errors ``e``."""
        return {}

    def evaluate(self, e, phi, gamma, r_n):
        """``(u, sigma, state derivatives)`` from errors and canonical-form terms."""
        raise NotImplementedError

    def gains(self) -> dict:
        """The law's gains by name (for tables and JSON results)."""
        raise NotImplementedError

    # -- shared machinery --------------------------------------------------------
    def poles(self):
        """Roots of :meth:`polynomial` (python-control), sorted."""
        return hurwitz_roots(self.polynomial())[0]

    @property
    def is_hurwitz(self) -> bool:
        """Whether all roots of :meth:`polynomial` have negative real part."""
        return hurwitz_roots(self.polynomial())[1]

    def _check_hurwitz(self, what):
        roots, ok = hurwitz_roots(self.polynomial())
        if not ok and self.strict:
            raise ValueError(
                f"{self.name}: {what} gives the characteristic polynomial "
                f"{poly_string(self.polynomial())} with roots "
                f"{', '.join(f'{r:.4g}' for r in roots)}; not all have negative real part "
                "(not Hurwitz). Pass strict=False to simulate it anyway.")

    def check_model(self, normal_form):
        """Raise if the plant's relative degree is not the one the gains are for."""
        r = normal_form.relative_degree
        if r != self.order:
            raise ValueError(
                f"{self.name} with these gains is written for relative degree "
                f"{self.order}, but the output of {type(normal_form.model).__name__} has "
                f"relative degree {r}")

    def errors(self, t, xi):
        """Tracking errors ``e_i = xi_i - r_d^(i-1)`` and the feed-forward ``r_d^(n)``."""
        n = self.order
        r = self.reference.derivatives(t, n)
        ref = np.asarray(r[:n], dtype=float).reshape((n,) + (1,) * (np.ndim(xi) - 1))
        return xi - ref, r[n]

    def reset(self, t, xi):
        """Initialise the internal states from the first sample of ``xi``."""
        e, _ = self.errors(t, xi)
        runs = np.shape(e)[1:]
        state = self.initial_state(e)
        state.update({k: np.asarray(v, dtype=float) + np.zeros(runs)
                      for k, v in self.initial.items()})
        self.state = {k: np.array(v, dtype=float) for k, v in state.items()}

    def with_initial_state(self, **states):
        """A copy of the law whose internal states start at the given values.

        Parameters
        ----------
        **states : float or array_like of shape (N,)
            Starting values by state name (``omega`` for STA, ``z`` for ISMC
            and SSTA, ...), one per run of a batch if arrays. They replace the
            law's own choice, e.g. ISMC's ``z(0) = -sigma0`` (set ``z=0`` to see
            the reaching phase that (3.35)'s ``z(0) = 0`` brings back).

        Raises
        ------
        ValueError
            If a name is not one of the law's internal states.
        """
        unknown = sorted(set(states) - set(self.state_names))
        if unknown:
            raise ValueError(f"{self.name}: no internal state(s) {unknown}; it has "
                             f"{list(self.state_names)}")
        for k, v in states.items():
            if not np.all(np.isfinite(np.asarray(v, dtype=float))):
                raise ValueError(f"{self.name}: initial {k} = {v!r} must be finite")
        new = copy.copy(self)
        new.state = {}
        new.initial = {**self.initial, **states}
        return new

    def __call__(self, t, xi, phi, gamma):
        """``(u, sigma, derivatives of the internal states)`` at one sample."""
        e, r_n = self.errors(t, xi)
        return self.evaluate(e, phi, gamma, r_n)

    def step(self, t, xi, phi, gamma, Ts):
        """Output at ``t`` and internal states advanced to ``t + Ts``."""
        u, sigma, rates = self(t, xi, phi, gamma)
        for k, rate in rates.items():
            self.state[k] = self.state[k] + Ts * rate
        return u, sigma

    def __repr__(self):
        gains = ", ".join(f"{k}={_repr_gain(v)}" for k, v in self.gains().items())
        return f"{type(self).__name__}({gains}, reference={self.reference!r})"


class SurfaceLaw(Law):
    """A law on a surface ``c_1 e_1 + ... + c_m e_m + e_(m+1)`` with Hurwitz ``c``.

    FOSMC, STA and SSTA slide on (5.6) with ``m = n - 1``; FTSMC's ``S`` (5.29)
    stops one order earlier, ``m = n - 2``. The nominal closed loop is the
    surface's own dynamics, ``s^m + c_m s^(m-1) + ... + c_1``.
    """

    _order_above_surface = 1   # n - m

    def __init__(self, c, reference=0.0, strict=True):
        super().__init__(reference, strict)
        self.c = check_gains(self.name, "c", c, rule="positive" if strict else "finite")
        self._check_hurwitz(f"c = {tuple(self.c.tolist())}")

    @property
    def order(self):
        return self.c.size + self._order_above_surface

    def polynomial(self):
        return np.r_[1.0, self.c[::-1]]


def _repr_gain(v):
    if isinstance(v, numbers.Number):
        return f"{v:g}"
    return _fmt(np.atleast_1d(v))
