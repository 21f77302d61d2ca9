"""Ball and beam (GoogolTech GBB1004), Section 4.3.1.

State ``x = (r, r', beta, beta')``: ball position on the beam, its velocity,
beam angle and angular velocity. Input ``rho = T3 v_in`` (4.42).
"""

from __future__ import annotations

import copy
from functools import cached_property

import numpy as np

from ..params import BallBeamFriction, BallBeamParams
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
    friction : None, bool or BallBeamFriction, default None
        Joint and rolling friction, which (4.42) leaves out: ``True`` takes
        ``data/ball_beam_friction.csv`` (:class:`~smclab.params.BallBeamFriction`);
        ``None`` or ``False``, none (the model is then (4.44) bit for bit).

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

    def __init__(self, params=None, *, full=False, friction=None):
        super().__init__(params)
        self.full = bool(full)
        if friction is True:
            friction = BallBeamFriction.from_table()
        elif friction is False:
            friction = None
        if friction is not None and not isinstance(friction, BallBeamFriction):
            raise TypeError(
                f"BallBeam: friction must be None, True or a BallBeamFriction, "
                f"got {type(friction).__name__}"
            )
        self.friction = friction

    def vector_field(self, x, u, p, ns):
        r, r_dot, beta, beta_dot = x
        inertia = p.m * r * r + p.T1
        ball = -p.g * ns.sin(beta)
        if self.full:
            ball = ball + r * beta_dot * beta_dot
        beam = (
            u
            - (2 * p.m * r * r_dot + p.T2) * beta_dot
            - (p.m * p.g * r + p.L / 2 * p.M * p.g) * ns.cos(beta)
        )
        if self.friction is not None:  # without friction not even a + 0: (4.44) bit for bit
            joint, rolling = self.friction_forces(x, p, ns)
            beam = beam - joint
            ball = ball - rolling
        return (r_dot, ball / p.T4, beta_dot, beam / inertia)

    def friction_forces(self, x, p=None, ns=np):
        r"""The friction terms: at the joint (matched) and on the ball (unmatched).

        .. math::
            \tau_f = b_j\dot\beta + \tau_c\tanh(\dot\beta / v_j), \qquad
            f_r = \mu_r\, g\cos\beta\, \tanh(\dot r / v_r)

        :math:`\tau_f` is subtracted from :math:`\rho` in (4.42)'s first line,
        :math:`f_r` (a force per unit ball mass) from :math:`-g\sin\beta` in its
        second. ``tanh`` smooths the Coulomb and rolling terms: both are 0 at
        zero velocity with slope ``1/v``, and within 0.5 % of their Coulomb
        level beyond ``3 v`` (``v/sqrt(v^2 + eps^2)`` needs ``10 eps`` for that). The
        smoothing makes the model a smooth ODE, so fixed-step RK4 keeps its
        order; it is stable when ``Ts`` times the largest slope,
        ``(b_j + tau_c/v_j)/T1`` and ``mu_r g/(T4 v_r)``, stays well below 2.8.
        No stiction: at rest the friction is zero, so equilibria are those of (4.44).

        Returns
        -------
        (joint, rolling) : tuple of ndarray
            Zeros where the model has no friction.
        """
        p = self.params if p is None else p
        f = self.friction
        if f is None:
            return np.zeros(np.shape(x[0])), np.zeros(np.shape(x[0]))
        _, r_dot, beta, beta_dot = x
        joint = f.b_j * beta_dot + f.tau_c * ns.tanh(beta_dot / f.v_j)
        rolling = f.mu_r * p.g * ns.cos(beta) * ns.tanh(r_dot / f.v_r)
        return joint, rolling

    def output(self, x, p=None, ns=np):
        return x[0]

    @cached_property
    def constraints(self):
        L = self.params.L
        length = f" = {L:g} m" if np.ndim(L) == 0 else ""
        return (
            Constraint(
                "ball on the beam",
                f"0 <= r <= L{length}",
                "r",
                "m",
                quantity=lambda x: x[0],
                holds=lambda r: (r >= 0) & (r <= L),
            ),
            Constraint.symmetric("beam angle", "|beta| < pi/2", "beta", "rad", 2, np.pi / 2),
        )

    @cached_property
    def normal_form(self):
        if self.full or self.friction is not None:
            return BallBeam(self.params).normal_form
        return super().normal_form

    def take(self, index):
        new = super().take(index)
        if self.friction is not None and self.friction.batch_size is not None:
            new = copy.copy(new)
            new.friction = self.friction.take(index)
        return new

    def __repr__(self):
        tail = "" if self.friction is None else f", friction={self.friction!r}"
        return f"BallBeam(full={self.full}{tail})"
