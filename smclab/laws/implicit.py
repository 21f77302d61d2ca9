"""Implicit (backward Euler) discretisation of FOSMC, ISMC and super-twisting.

The explicit laws evaluate ``sign(sigma_k)`` at the sample and hold it; the
implicit ones take the set-valued sign at the next sample, ``sigma_(k+1)``, of
the nominal sliding dynamics discretised by backward Euler over one sample
period ``Ts`` (Acary and Brogliato 2010; Brogliato, Polyakov and Efimov
2020). The inclusion has one solution, in closed form, so each law stays one
kernel; the law is written for its ``Ts`` (:attr:`~smclab.laws.base.Controller.sample_period`).
"""

from __future__ import annotations

import numpy as np

from .. import validation
from .base import LawKernel
from .common import surface
from .fosmc import FOSMC, fosmc_switched
from .ismc import ISMC, ismc_initial, ismc_switched
from .super_twisting import SuperTwisting, _through_gamma

__all__ = [
    "ImplicitFOSMC",
    "ImplicitISMC",
    "ImplicitSuperTwisting",
    "implicit_sign",
    "implicit_fosmc_control",
    "implicit_ismc_control",
    "implicit_super_twisting_step",
    "implicit_super_twisting_control",
]


def implicit_sign(sigma, K, Ts):
    """The selection ``s`` of ``Sgn(sigma_(k+1))`` with ``sigma_(k+1) = sigma - K Ts s``.

    The backward Euler step of ``sigma' = -K Sgn(sigma)`` has the one solution
    ``s = proj_[-1, 1](sigma / (K Ts))``: ``sigma_(k+1) = 0`` when
    ``|sigma| <= K Ts``, else ``sigma_(k+1) = sigma - K Ts sign(sigma)``.

    Parameters
    ----------
    sigma : float or ndarray
        The sliding variable at the sample.
    K, Ts : float
        The switching gain and the sample period.

    Returns
    -------
    float or ndarray
        ``s``, in ``[-1, 1]``.
    """
    return np.minimum(np.maximum(sigma / (K * Ts), -1.0), 1.0)


def implicit_fosmc_control(c, K, Ts, e, r_n, phi, gamma):
    """``(u, sigma)`` of :class:`ImplicitFOSMC`, all runs (arrays) or one (numbers).

    Parameters
    ----------
    c : ndarray
        Surface gains ``(c_1, ..., c_(n-1))``.
    K, Ts : float
        Switching gain and sample period.
    e, r_n, phi, gamma
        As every kernel takes them (:class:`~smclab.laws.base.LawKernel`).

    Returns
    -------
    u, sigma : float or ndarray
        The input and the sliding variable, one per run.
    """
    sigma, known = surface(c, e)
    return fosmc_switched(known, r_n, phi, gamma, K * implicit_sign(sigma, K, Ts)), sigma


def implicit_ismc_control(c, k0, K, Ts, z, e, r_n, phi, gamma):
    """``(u, sigma, z')`` of :class:`ImplicitISMC`, all runs (arrays) or one (numbers).

    Parameters
    ----------
    c, k0, K, z, e, r_n, phi, gamma
        As for :func:`~smclab.laws.ismc.ismc_control`.
    Ts : float
        The sample period.

    Returns
    -------
    u, sigma, z_rate : float or ndarray
        As for :func:`~smclab.laws.ismc.ismc_control`.
    """
    sigma0, known = surface(c, e)
    sigma = sigma0 + z
    switch = K * implicit_sign(sigma, K, Ts)
    return ismc_switched(sigma, known, -k0 @ e, r_n, phi, gamma, switch)


def implicit_ismc_initial(c, k0, K, Ts, e):
    """``(z(0),)`` of :class:`ImplicitISMC`: ISMC's ``z(0) = -sigma0(e(0))``."""
    return ismc_initial(c, k0, K, e)


def implicit_super_twisting_step(k, Ts, sigma, omega):
    """The backward Euler step of super-twisting's sliding dynamics, in closed form.

    Solves for ``y = sigma_(k+1)`` and ``s`` in ``Sgn(y)``

    .. math::
        y = \\sigma + T_s\\left(-k_1 |y|^{1/2} s - k_2 y + \\omega_{k+1}\\right),
        \\qquad \\omega_{k+1} = \\omega + T_s(-k_3 s - k_4 y),

    that is ``a y + b |y|^(1/2) s + c s = w`` with ``a = 1 + Ts k2 + Ts^2 k4``,
    ``b = Ts k1``, ``c = Ts^2 k3`` and ``w = sigma + Ts omega``. The left side
    is monotone in ``y``: ``y = 0`` (``s = w / c``) when ``|w| <= c``, else
    ``|y|^(1/2)`` is the positive root of ``a r^2 + b r = |w| - c``.

    Parameters
    ----------
    k : ndarray
        ``(k_1, k_2, k_3, k_4)``, with ``k_1, k_3 > 0``.
    Ts : float
        The sample period.
    sigma, omega : float or ndarray
        The sliding variable and the integral state at the sample.

    Returns
    -------
    y, s : float or ndarray
        ``sigma_(k+1)`` and the selection of ``Sgn(y)``.
    """
    k1, k2, k3, k4 = k
    a, b, c = 1.0 + Ts * k2 + Ts * Ts * k4, Ts * k1, Ts * Ts * k3
    w = sigma + Ts * omega
    m = np.maximum(np.abs(w) - c, 0.0)
    r = 2.0 * m / (b + np.sqrt(b * b + 4.0 * a * m))  # the positive root, without cancellation
    return np.sign(w) * r * r, np.minimum(np.maximum(w / c, -1.0), 1.0)


def implicit_super_twisting_control(c, k, Ts, omega, e, r_n, phi, gamma):
    """``(u, sigma, omega')`` of :class:`ImplicitSuperTwisting`, all runs or one.

    The input makes the nominal ``sigma`` reach the step's ``y`` over the
    period, ``rho_1 = (y - sigma) / Ts``, and ``omega'`` takes ``omega`` to
    the step's ``omega_(k+1)`` (the simulator's forward Euler of the rate).

    Parameters
    ----------
    c, k, omega, e, r_n, phi, gamma
        As for :func:`~smclab.laws.super_twisting.super_twisting_control`.
    Ts : float
        The sample period.

    Returns
    -------
    u, sigma, omega_rate : float or ndarray
        As for :func:`~smclab.laws.super_twisting.super_twisting_control`.
    """
    sigma, known = surface(c, e)
    y, s = implicit_super_twisting_step(k, Ts, sigma, omega)
    rho1 = (y - sigma) / Ts
    return _through_gamma(rho1, known, phi, r_n, gamma), sigma, -k[2] * s - k[3] * y


def _period(owner, Ts):
    return validation.scalar(owner, "Ts", Ts)


class ImplicitFOSMC(FOSMC):
    r"""First-order SMC on the surface (5.43), discretised implicitly.

    .. math::
        \rho_k = \frac{1}{\gamma}\left(-\sum_i c_i e_{i+1} - \varphi + r_d^{(n)}
                 - K\,\mathrm{proj}_{[-1,1]}\frac{\sigma_k}{K T_s}\right)

    the backward Euler step of :math:`\dot\sigma = -K\,\mathrm{Sgn}\,\sigma`
    (:func:`implicit_sign`). Away from the surface it is :class:`FOSMC`; within
    ``|sigma| <= K Ts`` it takes ``sigma`` to zero in one period instead of switching.

    Parameters
    ----------
    c, K, reference, strict
        As for :class:`~smclab.laws.fosmc.FOSMC`.
    Ts : float
        The sample period the law is written for, positive; the simulation's must be it.
    """

    name = "implicit FOSMC"

    def __init__(self, c, K, reference=0.0, strict=True, *, Ts):
        super().__init__(c, K, reference, strict)
        self.Ts = self.sample_period = _period(self.name, Ts)

    def settings(self):
        return {**super().settings(), "Ts": self.Ts}

    def kernel(self):
        return LawKernel(implicit_fosmc_control, (self.c, self.K, self.Ts))


class ImplicitISMC(ISMC):
    r"""Integral SMC (4.31)-(4.34) with the switching term discretised implicitly.

    The manifold, its start ``z(0) = -sigma0(e(0))`` and the nominal input are
    :class:`~smclab.laws.ismc.ISMC`'s; ``K sign(sigma)`` is replaced by
    ``K proj_[-1, 1](sigma / (K Ts))``, the backward Euler step of
    :math:`\dot\sigma = -K\,\mathrm{Sgn}\,\sigma` (:func:`implicit_sign`).

    Parameters
    ----------
    c, k0, K, reference, strict
        As for :class:`~smclab.laws.ismc.ISMC`.
    Ts : float
        The sample period the law is written for, positive.
    """

    name = "implicit ISMC"

    def __init__(self, c, k0, K, reference=0.0, strict=True, *, Ts):
        super().__init__(c, k0, K, reference, strict)
        self.Ts = self.sample_period = _period(self.name, Ts)

    def settings(self):
        return {**super().settings(), "Ts": self.Ts}

    def kernel(self):
        return LawKernel(
            implicit_ismc_control,
            (self.c, self.k0, self.K, self.Ts),
            initial=implicit_ismc_initial,
        )


class ImplicitSuperTwisting(SuperTwisting):
    r"""Super-twisting (5.20) on the surface (5.44), discretised implicitly.

    Each sample solves the backward Euler step of the sliding dynamics
    :math:`\dot\sigma = -k_1|\sigma|^{1/2}\mathrm{Sgn}\,\sigma - k_2\sigma + \omega`,
    :math:`\dot\omega = -k_3\,\mathrm{Sgn}\,\sigma - k_4\sigma` for
    ``sigma_(k+1)`` (a scalar root, in closed form:
    :func:`implicit_super_twisting_step`) and applies the input that reaches it.

    Parameters
    ----------
    c, k, reference, strict, omega0
        As for :class:`~smclab.laws.super_twisting.SuperTwisting`.
    Ts : float
        The sample period the law is written for, positive.

    Notes
    -----
    The idea is Brogliato, Polyakov and Efimov's (IEEE TAC 65, 2020): the
    backward Euler step of the sliding dynamics, one scalar root per sample.
    The equations here are our backward Euler of (5.20), ``k2`` and ``k4``
    included, checked by the tests (the inclusion's residual, a bracketed
    root), not transcribed from the paper.
    """

    name = "implicit STA"

    def __init__(self, c, k, reference=0.0, strict=True, omega0=0.0, *, Ts):
        super().__init__(c, k, reference, strict, omega0)
        self.Ts = self.sample_period = _period(self.name, Ts)

    def settings(self):
        return {**super().settings(), "Ts": self.Ts}

    def kernel(self):
        return LawKernel(implicit_super_twisting_control, (self.c, self.k, self.Ts))
