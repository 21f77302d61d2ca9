"""First-order sliding-mode control, (5.37)-(5.43)."""

from __future__ import annotations

import numpy as np

from .. import validation
from .base import LawKernel, SurfaceLaw
from .common import surface

__all__ = ["FOSMC", "fosmc_control", "fosmc_switched"]


def fosmc_control(c, K, e, r_n, phi, gamma):
    """``(u, sigma)`` of :class:`FOSMC` for all runs (arrays) or one run (numbers).

    Parameters
    ----------
    c : ndarray
        Surface gains ``(c_1, ..., c_(n-1))``.
    K : float
        Switching gain.
    e, r_n, phi, gamma
        The errors, the reference's n-th derivative and the canonical form, as
        every kernel takes them (:class:`~smclab.laws.base.LawKernel`).

    Returns
    -------
    u, sigma : float or ndarray
        The input and the sliding variable, one per run.
    """
    sigma, known = surface(c, e)
    return fosmc_switched(known, r_n, phi, gamma, K * np.sign(sigma)), sigma


def fosmc_switched(known, r_n, phi, gamma, switch):
    """The input that gives ``sigma' = -switch + gamma Delta`` on the surface (5.6).

    Parameters
    ----------
    known : float or ndarray
        ``c_1 e_2 + ... + c_(n-1) e_n``, the known part of ``sigma'``
        (:func:`~smclab.laws.common.surface`).
    r_n, phi, gamma
        As every kernel takes them (:class:`~smclab.laws.base.LawKernel`).
    switch : float or ndarray
        The switching term: ``K sign(sigma)`` for :class:`FOSMC`, its implicit
        value for :class:`~smclab.laws.implicit.ImplicitFOSMC`.

    Returns
    -------
    float or ndarray
        The input, one per run.
    """
    return (-known - phi + r_n - switch) / gamma


class FOSMC(SurfaceLaw):
    r"""First-order SMC on the surface (5.43).

    .. math::
        \sigma = c_1 e_1 + \dots + c_{n-1} e_{n-1} + e_n, \qquad
        \rho = \frac{1}{\gamma}\left(-\sum_i c_i e_{i+1} - \varphi + r_d^{(n)}
               - K\,\mathrm{sign}(\sigma)\right)

    so that :math:`\dot\sigma = -K\,\mathrm{sign}\,\sigma + \gamma\Delta`.

    Parameters
    ----------
    c : sequence of float
        Surface gains ``(c1, ..., c_(n-1))``; the sliding dynamics
        ``s^(n-1) + c_(n-1) s^(n-2) + ... + c1`` must be Hurwitz.
    K : float
        Switching gain, positive; sliding needs ``K > max |gamma Delta|`` (5.14).
    reference, strict
        See :class:`~smclab.laws.base.Law`.

    Notes
    -----
    The thesis prints (5.40) with ``- K sign(sigma)`` outside the factor
    ``1/h_s``. The ball-and-beam's ``h_s = gamma`` is negative, so that law
    pushes ``sigma`` away from zero; here the switching term is inside, as
    (5.10)-(5.11) require.
    """

    name = "FOSMC"

    def __init__(self, c, K, reference=0.0, strict=True):
        super().__init__(c, reference, strict)
        self.K = validation.scalar(self.name, "K", K)

    def gain_arguments(self):
        return {"c": self.c, "K": self.K}

    def kernel(self):
        return LawKernel(fosmc_control, (self.c, self.K))
