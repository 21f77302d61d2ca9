"""Integral sliding-mode control, (4.29)-(4.34), (4.49)-(4.54), (5.22)-(5.27)."""

from __future__ import annotations

import numpy as np

from .. import validation
from .base import Law, LawKernel
from .common import surface
from .linear import PolePlacement, place_gains

__all__ = [
    "ISMC",
    "ISMCVariant",
    "ismc_control",
    "ismc_with_nominal",
    "ismc_switched",
    "ismc_initial",
]


def ismc_control(c, k0, K, z, e, r_n, phi, gamma):
    """``(u, sigma, z')`` of :class:`ISMC` for all runs (arrays) or one run (numbers).

    Parameters
    ----------
    c : ndarray
        Gains of ``sigma_0``, ``(c_1, ..., c_(n-1))``.
    k0 : ndarray
        ``(k_1, ..., k_n)`` of the nominal input ``rho_0 = -k0 . e``.
    K : float
        Switching gain.
    z : float or ndarray
        The integral term of the manifold, one per run.
    e, r_n, phi, gamma
        The errors, the reference's n-th derivative and the canonical form, as
        every kernel takes them (:class:`~smclab.laws.base.LawKernel`).

    Returns
    -------
    u, sigma, z_rate : float or ndarray
        The input, the sliding variable and ``z'``, one per run.
    """
    return ismc_with_nominal(c, K, z, e, -k0 @ e, r_n, phi, gamma)


def ismc_with_nominal(c, K, z, e, rho0, r_n, phi, gamma):
    """``(u, sigma, z')`` of (4.31)-(4.34) for a given nominal input ``rho0``.

    The ISMC's own ``rho0`` is ``-k0 e`` (:func:`ismc_control`); the Chapter 6
    variants (terminal, anti-windup) give another one to the same law.

    Parameters
    ----------
    c : ndarray
        Gains of ``sigma_0``, ``(c_1, ..., c_(n-1))``.
    K : float
        Switching gain.
    z : float or ndarray
        The integral term of the manifold, one per run.
    e : ndarray
        The tracking errors ``(e_1, ..., e_n)``: shape ``(n,)`` for one run,
        ``(n, N)`` for N runs.
    rho0 : float or ndarray
        The nominal input, one per run.
    r_n : float or ndarray
        The n-th derivative of the reference.
    phi, gamma : float or ndarray
        The canonical form's ``xi_n' = phi + gamma * rho`` at this state.

    Returns
    -------
    u, sigma, z_rate : float or ndarray
        The input, the sliding variable and ``z'``, one per run.
    """
    sigma0, known = surface(c, e)
    sigma = sigma0 + z
    return ismc_switched(sigma, known, rho0, r_n, phi, gamma, K * np.sign(sigma))


def ismc_switched(sigma, known, rho0, r_n, phi, gamma, switch):
    """``(u, sigma, z')`` of (4.31)-(4.34) for a given switching term.

    Parameters
    ----------
    sigma : float or ndarray
        The sliding variable ``sigma_0 + z``, one per run.
    known : float or ndarray
        ``c_1 e_2 + ... + c_(n-1) e_n`` (:func:`~smclab.laws.common.surface`).
    rho0, r_n, phi, gamma
        As for :func:`ismc_with_nominal`.
    switch : float or ndarray
        ``K sign(sigma)`` for :class:`ISMC`, its implicit value for
        :class:`~smclab.laws.implicit.ImplicitISMC`: ``sigma' = -switch + gamma Delta``.

    Returns
    -------
    u, sigma, z_rate : float or ndarray
        The input, the sliding variable and ``z'``, one per run.
    """
    u = rho0 + (-phi - (gamma - 1) * rho0 + r_n - switch) / gamma
    return u, sigma, -(known + rho0)


def ismc_initial(c, k0, K, e):
    """``(z(0),)`` with ``z(0) = -sigma0(e(0))``, so that ``sigma(0) = 0``.

    Parameters
    ----------
    c, k0, K : ndarray, ndarray, float
        The gains, as :func:`ismc_control` takes them (only `c` is used).
    e : ndarray
        The first errors, shape ``(n,)`` or ``(n, N)``.

    Returns
    -------
    tuple of (float or ndarray)
        ``(z(0),)``.
    """
    return (-surface(c, e)[0],)


class ISMC(PolePlacement):
    r"""Integral SMC: nominal input by pole placement plus an integral manifold.

    .. math::
        \rho_0 &= -K_0^T e, \qquad \sigma = \sigma_0(e) + z,
        \quad \sigma_0 = c_1 e_1 + \dots + c_{n-1} e_{n-1} + e_n, \\
        \dot z &= -\Big(\sum_{i=1}^{n-1} c_i e_{i+1} + \rho_0\Big), \qquad
        z(0) = -\sigma_0(e(0)), \\
        \rho &= \rho_0 + \frac{1}{\gamma}\left(-\varphi - (\gamma - 1)\rho_0
               + r_d^{(n)} - K\,\mathrm{sign}\,\sigma\right)

    (4.31)-(4.34). Then :math:`\sigma(0) = 0` and
    :math:`\dot\sigma = -K\,\mathrm{sign}\,\sigma + \gamma\Delta`: the loop
    slides from the first instant and, on the manifold, behaves as the
    nominal chain ``e_n' = rho_0`` with poles set by ``k0``.

    Parameters
    ----------
    c : sequence of float
        Gains of ``sigma_0``, ``(c1, ..., c_(n-1))``. They shape the manifold
        but not the closed loop, so they need not be Hurwitz.
    k0 : sequence of float
        ``(k1, ..., kn)`` of ``rho_0``; ``s^n + kn s^(n-1) + ... + k1`` must be
        Hurwitz unless ``strict=False``.
    K : float
        Switching gain, ``K > max |gamma Delta|`` (4.40).
    reference, strict
        See :class:`~smclab.laws.base.Law`.

    Notes
    -----
    (4.51) and (5.47) print ``z' = -c1 xi2 + c2 xi3 + c3 xi4 - phi - gamma rho0``,
    which differs from (4.31)/(5.25) in the signs of the c2, c3 terms and in
    two extra terms; with the control (4.52) it does not keep ``sigma`` at zero.
    This class uses (4.31).
    """

    name = "ISMC"
    state_names = ("z",)

    def __init__(self, c, k0, K, reference=0.0, strict=True):
        super().__init__(k0, reference, strict)
        self.c = validation.array(self.name, "c", c, length=self.order - 1, rule="finite")
        self.K = validation.scalar(self.name, "K", K)

    @classmethod
    def from_poles(cls, c, poles, K, reference=0.0, method="place"):
        """ISMC whose nominal closed loop has ``poles`` (see :func:`place_gains`)."""
        return cls(c, place_gains(poles, method), K, reference=reference)

    def gain_arguments(self):
        return {"c": self.c, "k0": self.k0, "K": self.K}

    def kernel(self):
        return LawKernel(ismc_control, (self.c, self.k0, self.K), initial=ismc_initial)


class ISMCVariant(ISMC):
    """Base of the ISMC variants whose control is their own arithmetic (not a kernel).

    They keep ISMC's manifold and its start, ``z(0) = -sigma0(e(0))``
    (:func:`ismc_initial`), and write their own :meth:`_evaluate`; having no
    kernel, they run with the numpy backend only.
    """

    kernel = Law.kernel  # none: each variant's control is its own arithmetic

    def _initial_state(self, e, form):
        return {"z": ismc_initial(self.c, self.k0, self.K, e)[0]}
