"""Ball and beam (GoogolTech GBB1004), Section 4.3.1.

State ``x = (r, r', beta, beta')``: ball position on the beam, its velocity,
beam angle and angular velocity. Input ``rho = T3 v_in`` (4.42).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..params import BallBeamParams
from .base import Constraint, Model

__all__ = ["BallBeam"]


class BallBeam(Model):
    """The ball-and-beam model (4.44), or the full model (4.42).

    Parameters
    ----------
    params : BallBeamParams, optional
        Default: Table 4.1 from ``data/``, with T1...T4 derived by (4.43).
    full : bool, default False
        Keep the centripetal term ``r beta'^2 / T4`` of (4.42) in the ball's
        acceleration. The thesis' state-space model (4.44), on which its
        controllers are designed, drops it.

    Notes
    -----
    The model is valid while the ball is on the beam, ``0 <= r <= L``, and
    ``|beta| < pi/2``; at ``cos(beta) = 0`` the input-output transformation
    (4.45) is singular. The canonical form is always that of (4.44): with the
    centripetal term the relative degree of ``y = r`` is 3 where ``beta' != 0``
    and undefined where ``beta' = 0`` (the ball-and-beam's well-known ill-defined
    relative degree), so the laws are designed on (4.44) as in the thesis.

    Examples
    --------
    >>> import smclab
    >>> plant = smclab.BallBeam()
    >>> round(float(plant.params.T1), 3)
    15.681
    """

    state_names = ("r", "r_dot", "beta", "beta_dot")
    state_units = ("m", "m/s", "rad", "rad/s")
    input_name = "rho"
    output_name = "r"
    params_class = BallBeamParams

    def __init__(self, params=None, *, full=False):
        super().__init__(params)
        self.full = bool(full)

    def vector_field(self, x, u, p, ns):
        r, r_dot, beta, beta_dot = x
        inertia = p.m * r * r + p.T1
        ball = -p.g * ns.sin(beta)
        if self.full:
            ball = ball + r * beta_dot * beta_dot
        beam = (u - (2 * p.m * r * r_dot + p.T2) * beta_dot
                - (p.m * p.g * r + p.L / 2 * p.M * p.g) * ns.cos(beta))
        return (r_dot, ball / p.T4, beta_dot, beam / inertia)

    def output(self, x, p=None, ns=np):
        return x[0]

    @cached_property
    def constraints(self):
        L = self.params.L
        length = f" = {L:g} m" if np.ndim(L) == 0 else ""
        return (
            Constraint("ball on the beam", f"0 <= r <= L{length}", "r", "m",
                       quantity=lambda x: x[0],
                       holds=lambda r: (r >= 0) & (r <= L)),
            Constraint("beam angle", "|beta| < pi/2", "beta", "rad",
                       quantity=lambda x: x[2],
                       holds=lambda b: np.abs(b) < np.pi / 2),
        )

    @cached_property
    def normal_form(self):
        if self.full:
            return BallBeam(self.params).normal_form
        return super().normal_form

    def __repr__(self):
        return f"BallBeam(full={self.full})"
