"""What the sliding-mode laws share, and what a new law provides.

Every law acts on the canonical form (5.3) of a plant of relative degree n,

    xi_1' = xi_2, ..., xi_n' = phi(x) + gamma(x) (rho + Delta),

through the tracking errors ``e_i = xi_i - r_d^(i-1)`` and knows nothing else
about the plant. A law is a description, not a running controller: it says
how its internal states (ISMC's z, STA's omega, ...) start, from the first
measurement (:meth:`Law.initial_state`), and maps the internal states and the
canonical form at a sample to the input, the sliding variable and the rates
of the internal states (:meth:`Law.evaluate`). :func:`smclab.simulate` owns
the internal states and advances them over each sample period by forward
Euler, as a digital controller does; one law object can serve any number of
simulations, one after the other or interleaved.

Implementing a law
------------------
A new law is a subclass of :class:`Law` (:class:`SurfaceLaw` for one on the
surface (5.6)) in a file of its own under ``smclab/laws/``, named in
``laws/__init__.py`` (and among the public names at the end of
``smclab/__init__.py`` for a top-level name). It provides:

1. ``name``: the short name of tables, legends and messages.
2. ``__init__(self, <gains>, reference=0.0, strict=True, <settings>)``: each
   gain checked with :mod:`smclab.validation` (an error names the law, the
   argument, the value and the rule), ``super().__init__(reference, strict)``
   called, and :meth:`Controller._check_hurwitz` where the gains set a nominal
   closed loop.
3. :attr:`Law.order`, the relative degree the gains are written for, and
   :meth:`Controller.polynomial`, the nominal closed loop's characteristic
   polynomial (:class:`SurfaceLaw` gives both from ``c``).
4. :meth:`Law.gain_arguments`, the gains as the constructor takes them, and
   :meth:`Law.settings` extended with every other argument the constructor
   takes; :attr:`Law.entry_prefix` for a vector gain whose entries the
   thesis' tables name otherwise. :meth:`Law.gains`, :meth:`Law.with_gains`,
   the sweep and the explorer then know the law's gains without code of theirs.
5. :meth:`Law.kernel`, the law's arithmetic as a :class:`LawKernel` of
   module-level functions, with :attr:`Controller.state_names` for its internal
   states: the base class evaluates it on arrays and ``backend="numba"``
   compiles it. A law whose arithmetic is not a kernel says
   ``kernel = Law.kernel`` (none) and writes :meth:`Law._evaluate` (and
   :meth:`Law._initial_state`): it runs with the numpy backend only.
6. :attr:`Controller.needs_extras`, if it needs pieces of the canonical form
   beyond ``xi``, ``phi`` and ``gamma``.
7. :attr:`Controller.sample_period`, for a law written in discrete time for
   one sample period (its kernel then takes it among its gains); the
   simulator refuses any other period.

``tests/test_contracts.py`` writes one in a few lines and runs it on both
backends and in a sweep.
"""

from __future__ import annotations

import copy
import difflib
import numbers
from typing import NamedTuple

import numpy as np

from .. import validation
from ..reference import as_reference

__all__ = ["Controller", "Law", "LawKernel", "LawOutput", "SurfaceLaw", "hurwitz_roots"]


class LawOutput(NamedTuple):
    """What a law gives at one sample.

    Attributes
    ----------
    u : ndarray
        The input, one per run (scalar or shape ``(N,)``).
    sigma : ndarray
        The sliding variable, same shape.
    rates : dict of str -> ndarray
        Time derivatives of the internal states, keyed like the state.
    """

    u: np.ndarray
    sigma: np.ndarray
    rates: dict


class LawKernel(NamedTuple):
    """A law's arithmetic as plain functions, for the compiled backend.

    The law's :meth:`Law.evaluate` calls the same functions on arrays (all
    runs at once); :mod:`smclab.compiled` compiles them with numba and calls
    them on one run's numbers, so the arithmetic is written once. The
    functions may call other module-level functions (they are compiled too)
    and ``np``.

    Attributes
    ----------
    control : callable
        ``control(*gains, *states, e, r_n, phi, gamma)`` returning
        ``(u, sigma, *rates)`` (``(u,)`` and no rates if ``sigma`` is False),
        the states and their rates in the order of :attr:`Law.state_names`.
        ``e`` holds the tracking errors ``(e_1, ..., e_n)``, shape ``(n,)`` for
        one run or ``(n, N)`` for N runs; ``r_n`` is the reference's n-th
        derivative; ``phi`` and ``gamma`` are the canonical form's
        ``xi_n' = phi + gamma * rho`` at this state.
    gains : tuple
        The gains, numbers or 1-D float arrays, in the order ``control`` takes them.
    initial : callable or None
        ``initial(*gains, e) -> tuple``, the law's own choice of its states
        from the first errors; None: all zero.
    sigma : bool
        Whether ``control`` returns a sliding variable (else it is zero).
    """

    control: object
    gains: tuple
    initial: object = None
    sigma: bool = True


def hurwitz_roots(coeffs):
    """Roots of a polynomial (highest power first) and whether all have Re < 0.

    Uses python-control, so a notebook can show the same poles with its tools.

    Parameters
    ----------
    coeffs : array_like
        The coefficients, highest power first.

    Returns
    -------
    roots : ndarray of complex
        Sorted.
    hurwitz : bool
        Whether all have negative real part.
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


class Controller:
    """What :func:`smclab.simulate` runs: the base of every control law.

    A controller maps the measurement at a sample (the controller model's
    :class:`~smclab.normal_form.CanonicalForm`, which also carries the
    measured state ``form.x``) and its internal states to the input; the
    simulator owns the internal states. :class:`Law` acts on the canonical
    form through the tracking errors; :class:`~smclab.laws.classical.StateLaw`
    feeds back the measured state and has neither a reference nor a relative
    degree.

    Parameters
    ----------
    strict : bool, default True
        Refuse gains whose nominal closed loop is not Hurwitz. With
        ``strict=False`` such gains are accepted (and :attr:`is_hurwitz` is
        False), so that a printed gain set can be simulated to show what it
        does.
    """

    name = "law"
    state_names: tuple = ()

    #: Names of the pieces of :attr:`CanonicalForm.extras` the law needs.
    needs_extras: tuple = ()

    #: The sample period (s) a discrete-time law is written for (an implicit
    #: discretisation's), or None for a law of continuous time sampled at any
    #: period. :func:`smclab.simulate` refuses another period (:meth:`check_sample_period`).
    sample_period = None

    def __init__(self, strict=True):
        self.strict = bool(strict)
        self.initial = {}  # internal states' starting values chosen by the user

    def polynomial(self):
        """Characteristic polynomial (highest power first) of the nominal closed loop."""
        raise NotImplementedError

    def gains(self) -> dict:
        """The law's gains by name (for tables and JSON results)."""
        raise NotImplementedError

    def check_model(self, normal_form):
        """Raise if the controller's canonical form is not one the law is written for."""
        raise NotImplementedError

    def check_sample_period(self, Ts):
        """Raise if the law is written for a sample period (:attr:`sample_period`) other than `Ts`.

        Raises
        ------
        ValueError
            Naming the law, both periods and the rule.
        """
        own = self.sample_period
        if own is not None and abs(Ts - own) > 1e-12 * own:
            raise ValueError(
                f"{self.name} is written for the sample period Ts = {own:g} s, but the "
                f"simulation samples at Ts = {Ts:g} s: a discrete-time law runs at its own "
                "period (build the law with Ts equal to the simulation's)"
            )

    def initial_state(self, t, form):
        """The internal states at the first sample (a dict, one entry per state name)."""
        raise NotImplementedError

    def evaluate(self, t, state, form):
        """The :class:`LawOutput` at one sample."""
        raise NotImplementedError

    def kernel(self):
        """The law's arithmetic as a :class:`LawKernel`, or None (see :meth:`Law.kernel`)."""
        return None

    # -- shared machinery --------------------------------------------------------
    def poles(self):
        """Roots of :meth:`polynomial` (python-control), sorted."""
        return hurwitz_roots(self.polynomial())[0]

    @property
    def is_hurwitz(self) -> bool:
        """Whether all roots of :meth:`polynomial` have negative real part."""
        return hurwitz_roots(self.polynomial())[1]

    def _check_hurwitz(self, what):
        if not self.strict:  # nothing to refuse: a gain map builds thousands of these
            return
        roots, ok = hurwitz_roots(self.polynomial())
        if not ok:
            raise ValueError(
                f"{self.name}: {what} gives the characteristic polynomial "
                f"{poly_string(self.polynomial())} with roots "
                f"{', '.join(f'{r:.4g}' for r in roots)}; not all have negative real part "
                "(not Hurwitz). Pass strict=False to simulate it anyway."
            )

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
            raise ValueError(
                f"{self.name}: no internal state(s) {unknown}; it has {list(self.state_names)}"
            )
        for k, v in states.items():
            validation.finite(self.name, f"initial {k}", v)
        new = copy.copy(self)
        new.initial = {**self.initial, **states}
        return new

    def __repr__(self):
        gains = ", ".join(f"{k}={_repr_gain(v)}" for k, v in self.gains().items())
        return f"{type(self).__name__}({gains})"


class Law(Controller):
    """Base class of the laws on the canonical form, through the tracking errors.

    Parameters
    ----------
    reference : float, callable or Reference, default 0
        The reference ``r_d(t)`` for the output.
    strict : bool, default True
        See :class:`Controller`.
    """

    def __init__(self, reference=0.0, strict=True):
        super().__init__(strict)
        self.reference = as_reference(reference)

    #: The prefix of a vector gain's entries in :meth:`gains` where it is not the
    #: argument's own name (the entries of ``c`` are ``c1, c2, ...``): argument -> prefix.
    entry_prefix: dict = {}

    # -- to be provided by each law ----------------------------------------------
    @property
    def order(self) -> int:
        """Relative degree of the plant the gains are written for."""
        raise NotImplementedError

    def gain_arguments(self) -> dict:
        """The gains as the constructor takes them: argument -> number or 1-D array."""
        raise NotImplementedError

    def settings(self) -> dict:
        """The constructor's other arguments, by name: with :meth:`gain_arguments`, the
        law's class rebuilds the law from them (:meth:`with_gains`)."""
        return {"reference": self.reference, "strict": self.strict}

    def kernel(self):
        """The law's arithmetic as a :class:`LawKernel`, or None if it has none.

        A law with a kernel is defined by it: :meth:`initial_state` and
        :meth:`evaluate` call its functions on arrays (all runs at once), and
        ``backend="numba"`` compiles them. A subclass that writes its own
        arithmetic instead (:meth:`_evaluate`, :meth:`_initial_state`,
        :meth:`errors`, ...) defines this method too, or says
        ``kernel = Law.kernel`` where its arithmetic has no kernel (see
        :meth:`__init_subclass__`).

        Returns
        -------
        LawKernel or None
        """
        return None

    # -- the gains, by the thesis' names -----------------------------------------
    def _gain_entries(self):
        """``[(name, argument, index or None, value)]``: each number of the gains."""
        out = []
        for argument, value in self.gain_arguments().items():
            if np.ndim(value) == 0:
                out.append((argument, argument, None, value))
                continue
            prefix = self.entry_prefix.get(argument, argument)
            out += [(f"{prefix}{i + 1}", argument, i, float(v)) for i, v in enumerate(value)]
        return out

    def gains(self) -> dict:
        """The law's gains by the names of the thesis' tables, one number each.

        A scalar gain keeps its argument's name (``K``, ``alpha``, ``mu``, ...);
        the entries of a vector gain are numbered from 1 after its
        :attr:`entry_prefix` (``c1, c2, c3`` of ``c``; ``k1 .. k4`` of STA's
        ``k``; ``k1 .. kn`` of ISMC's and PolePlacement's ``k0``).

        Returns
        -------
        dict of str -> float or int
            In the order of :meth:`gain_arguments`.

        Examples
        --------
        >>> from smclab.laws import ISMC
        >>> ISMC(c=(1.2, 1.2, 0.11), k0=(24, 50, 35, 10), K=5).gains()
        {'c1': 1.2, 'c2': 1.2, 'c3': 0.11, 'k1': 24.0, 'k2': 50.0, 'k3': 35.0, 'k4': 10.0, 'K': 5.0}
        """
        return {name: value for name, _, _, value in self._gain_entries()}

    def with_gains(self, **values):
        """A law of the same class with some gains, named as :meth:`gains` names them, changed.

        The reference, the strictness, the other settings and the internal
        states' starting values (:meth:`with_initial_state`) are kept. The
        constructor checks the new gains as for any law, so a set it refuses
        (not Hurwitz, ``p >= q``, ...) raises its error here.

        Parameters
        ----------
        **values : float
            Gain name -> its new value; an integer gain (FTSMC's ``p``, ``q``)
            takes a whole number as an int.

        Returns
        -------
        Law
            A new law (or this one, if `values` is empty); this one is unchanged.

        Raises
        ------
        ValueError
            For a name that is not one of :meth:`gains` (the message lists them), a
            value that is not finite, or gains the law's constructor refuses.
        TypeError
            For a value that is not a number.

        Examples
        --------
        >>> from smclab.laws import FOSMC
        >>> FOSMC(c=(80, 48, 24), K=50).with_gains(c3=20, K=8).gains()
        {'c1': 80.0, 'c2': 48.0, 'c3': 20.0, 'K': 8.0}
        """
        if not values:
            return self
        entries = {name: (argument, index) for name, argument, index, _ in self._gain_entries()}
        arguments = {
            k: np.array(v, dtype=float) if np.ndim(v) else v
            for k, v in self.gain_arguments().items()
        }
        owner = f"{self.name}.with_gains"
        for name, value in values.items():
            if name not in entries:
                hint = difflib.get_close_matches(name, list(entries), n=1)
                raise ValueError(
                    f"{owner}: {name!r} is not a gain of {self.name}"
                    + (f" (did you mean {hint[0]!r}?)" if hint else "")
                    + f"; its gains are {', '.join(entries)}"
                )
            number = validation.scalar(owner, name, value, rule="finite")
            argument, index = entries[name]
            if index is not None:
                arguments[argument][index] = number
            elif isinstance(arguments[argument], numbers.Integral) and number.is_integer():
                arguments[argument] = int(number)
            else:
                arguments[argument] = number
        new = type(self)(**arguments, **self.settings())
        new.initial = dict(self.initial)
        return new

    #: The methods that make up a law's arithmetic: a class defining one of them
    #: defines :meth:`kernel` too, so that an inherited kernel never stands for it.
    _ARITHMETIC = ("_evaluate", "_initial_state", "errors", "evaluate", "initial_state")

    def __init_subclass__(cls, **kwargs):
        """Refuse a subclass that changes an inherited kernel's arithmetic but not its kernel.

        The compiled backend runs a law's kernel; a subclass that writes its own
        arithmetic (one of :attr:`_ARITHMETIC`) while a parent defines a kernel
        would be compiled as its parent. It must say what its kernel is:
        ``kernel = Law.kernel`` (none: the numpy backend only) or a method of its own.

        Raises
        ------
        TypeError
            Naming the class, the methods it defines and the kernel it inherits.
        """
        super().__init_subclass__(**kwargs)
        own = vars(cls)
        changed = [m for m in Law._ARITHMETIC if m in own]
        if changed and "kernel" not in own and cls.kernel is not Law.kernel:
            raise TypeError(
                f"{cls.__name__} defines {', '.join(changed)} but not kernel(), so the kernel "
                f"of {cls.kernel.__qualname__.split('.')[0]} would stand for its arithmetic in "
                "the compiled backend: define kernel(), or write kernel = Law.kernel if "
                "this arithmetic has none (it then runs with backend='numpy' only)"
            )

    def _arithmetic(self):
        """The kernel the base class's :meth:`_evaluate` and :meth:`_initial_state` use: the
        law's own, or where it has none the nearest parent's (which a subclass's own
        arithmetic builds on through ``super()``)."""
        for cls in type(self).__mro__:
            kernel = vars(cls).get("kernel")
            found = kernel(self) if kernel is not None else None
            if found is not None:
                return found
        return None

    def _initial_state(self, e, form):
        """The law's own choice of internal states from the first errors ``e``.

        The kernel's ``initial`` function if it has one, else zero for each
        of :attr:`state_names`.
        """
        kernel = self._arithmetic()
        if kernel is not None and kernel.initial is not None:
            return dict(zip(self.state_names, kernel.initial(*kernel.gains, e)))
        zero = np.zeros(np.shape(e)[1:])
        return {name: zero for name in self.state_names}

    def _evaluate(self, e, r_n, state, form):
        """:class:`LawOutput` from the errors, the feed-forward ``r_d^(n)``, the
        internal states and the canonical form: the kernel's ``control`` on arrays.

        Raises
        ------
        NotImplementedError
            For a law with neither a kernel nor an ``_evaluate`` of its own.
        """
        kernel = self._arithmetic()
        if kernel is None:
            raise NotImplementedError(
                f"{type(self).__name__} defines neither kernel() nor _evaluate()"
            )
        names = self.state_names
        states = [state[name] for name in names]
        out = kernel.control(*kernel.gains, *states, e, r_n, form.phi, form.gamma)
        if kernel.sigma:
            u, sigma, *rates = out
        else:
            (u, *rates), sigma = out, np.zeros(np.shape(e)[1:])
        return LawOutput(u, sigma, dict(zip(names, rates)) if names else {})

    def check_model(self, normal_form):
        """Raise if the controller's canonical form is not the one the law is written for.

        The relative degree must be the law's :attr:`order` (ValueError) and the
        form must supply every piece the law :attr:`needs_extras` (TypeError).
        """
        r = normal_form.relative_degree
        if r != self.order:
            raise ValueError(
                f"{self.name} with these gains is written for relative degree "
                f"{self.order}, but the output of {type(normal_form.model).__name__} has "
                f"relative degree {r}"
            )
        self._check_extras(getattr(normal_form, "extras_names", ()))

    def _check_extras(self, names):
        missing = [k for k in self.needs_extras if k not in names]
        if missing:
            raise TypeError(
                f"{self.name} needs the canonical form's {missing}, which this "
                "form does not supply: simulate with "
                "controller_model=CascadeModel(plant)"
            )

    def errors(self, t, xi):
        """Tracking errors ``e_i = xi_i - r_d^(i-1)`` and the feed-forward ``r_d^(n)``."""
        n = self.order
        r = self.reference.derivatives(t, n)
        ref = np.asarray(r[:n], dtype=float).reshape((n,) + (1,) * (np.ndim(xi) - 1))
        return xi - ref, r[n]

    def initial_state(self, t, form):
        """The internal states at the first sample.

        Parameters
        ----------
        t : float
            Time of the first sample.
        form : CanonicalForm
            The canonical form at the first measurement.

        Returns
        -------
        dict of str -> ndarray
            One entry per name of :attr:`state_names`, one value per run: the
            law's own choice (e.g. ISMC's ``z(0) = -sigma0``), replaced where
            :meth:`with_initial_state` set a value.
        """
        e, _ = self.errors(t, form.xi)
        runs = np.shape(e)[1:]
        state = self._initial_state(e, form)
        state.update(
            {k: np.asarray(v, dtype=float) + np.zeros(runs) for k, v in self.initial.items()}
        )
        return {k: np.array(v, dtype=float) for k, v in state.items()}

    def evaluate(self, t, state, form):
        """Input, sliding variable and internal-state rates at one sample.

        Parameters
        ----------
        t : float
            Sample time (for the reference).
        state : dict of str -> ndarray
            The internal states at ``t`` (see :meth:`initial_state`); not modified.
        form : CanonicalForm
            The canonical form at the measurement of ``t``.

        Returns
        -------
        LawOutput
        """
        e, r_n = self.errors(t, form.xi)
        return self._evaluate(e, r_n, state, form)

    def __repr__(self):
        gains = ", ".join(f"{k}={_repr_gain(v)}" for k, v in self.gain_arguments().items())
        return f"{type(self).__name__}({gains}, reference={self.reference!r})"


class SurfaceLaw(Law):
    """A law on a surface ``c_1 e_1 + ... + c_m e_m + e_(m+1)`` with Hurwitz ``c``.

    FOSMC, STA and SSTA slide on (5.6) with ``m = n - 1``; FTSMC's ``S`` (5.29)
    stops one order earlier, ``m = n - 2``. The nominal closed loop is the
    surface's own dynamics, ``s^m + c_m s^(m-1) + ... + c_1``.

    Parameters
    ----------
    c : sequence of float
        ``(c_1, ..., c_m)``, positive (finite with ``strict=False``) and Hurwitz.
    reference, strict
        See :class:`Law`.
    """

    _order_above_surface = 1  # n - m

    def __init__(self, c, reference=0.0, strict=True):
        super().__init__(reference, strict)
        self.c = validation.array(self.name, "c", c, rule="positive" if strict else "finite")
        self._check_hurwitz(f"c = {tuple(self.c.tolist())}")

    @property
    def order(self):
        return self.c.size + self._order_above_surface

    def polynomial(self):
        return np.r_[1.0, self.c[::-1]]


def _repr_gain(v):
    if isinstance(v, numbers.Number):
        return f"{v:g}"
    return "(" + ", ".join(f"{x:g}" for x in np.atleast_1d(v)) + ")"
