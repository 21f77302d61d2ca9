"""Inertia-wheel pendulum (Section 2.1.1, eq. (2.1)): a pendulum balanced by
the reaction torque of a wheel it carries."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..params import InertiaWheelParams
from .base import Constraint, Model

__all__ = ["InertiaWheelPendulum"]


class InertiaWheelPendulum(Model):
    """Inertia-wheel pendulum, state ``(q1, q1', q2, q2')``, upright at ``q1 = 0``.

    The equations of motion, in the shape of (2.1) with the input the thesis
    omits there, are::

        d11 q1'' + d12 q2'' - mgl sin(q1) = 0
        d12 q1'' + d12 q2''              = tau

    The output is the momentum-like ``y = d11 q1 + d12 q2``, whose first
    derivative is the pendulum's angular momentum and whose second is the
    gravity torque: its relative degree is 4, the full order, so the laws of
    Chapter 5 apply unchanged. Valid for ``|q1| < pi/2``, where ``cos(q1)``
    (and with it gamma) does not vanish.
    """

    state_names = ("q1", "q1_dot", "q2", "q2_dot")
    state_units = ("rad", "rad/s", "rad", "rad/s")
    input_name = "tau"
    output_name = "y"
    params_class = InertiaWheelParams

    def vector_field(self, x, u, p, ns):
        q1, q1_dot, q2, q2_dot = x
        q1_ddot = (p.mgl * ns.sin(q1) - u) / (p.d11 - p.d12)
        return (q1_dot, q1_ddot, q2_dot, u / p.d12 - q1_ddot)

    def output(self, x, p=None, ns=np):
        p = self.params if p is None else p
        return p.d11 * x[0] + p.d12 * x[2]

    @cached_property
    def constraints(self):
        return (Constraint("pendulum above the horizontal", "|q1| < pi/2", "q1", "rad",
                           quantity=lambda x: x[0],
                           holds=lambda q: np.abs(q) < np.pi / 2),)
