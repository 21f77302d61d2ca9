"""TORA, the translational oscillator with a rotational actuator (Section 4.1.1's list of
the class): a cart on a spring, moved only through the reaction of an eccentric mass it spins."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..params import ToraParams
from .base import Constraint, Model

__all__ = ["Tora"]


class Tora(Model):
    r"""TORA in a horizontal plane, state ``(x, x', theta, theta')``, torque input ``tau``.

    A cart of mass ``M`` on a spring ``k`` carries a proof mass ``m`` at radius
    ``e`` (inertia ``I_p`` about its centre) turned by the motor:

    .. math::
        (M + m)\ddot x + m e(\ddot\theta\cos\theta - \dot\theta^2\sin\theta) + kx = 0, \qquad
        m e\cos\theta\,\ddot x + (I_p + m e^2)\ddot\theta = \tau .

    The output is the position of the centre of mass,
    ``y = x + m e sin(theta) / (M + m)``: its second derivative is the spring
    force ``-k x / (M + m)``, so the torque first appears in ``y''''``, with
    ``gamma = k m e cos(theta) / ((M + m) det)``, ``det = (M + m)(I_p + m e^2) -
    (m e cos theta)^2``. A flat output of full relative degree 4, so the
    canonical-form pipeline of Chapter 4 applies unchanged. The TORA is the
    plant of the class (Section 4.1.1 lists it) whose underactuation is most
    unlike the ball and beam's: no gravity, the unactuated coordinate coupled
    by inertia and a spring. Valid for ``|theta| < pi/2``, where gamma does not
    vanish (the motor itself could turn further; the canonical form cannot).
    """

    state_names = ("x", "x_dot", "theta", "theta_dot")
    state_units = ("m", "m/s", "rad", "rad/s")
    input_name = "tau"
    output_name = "y"
    params_class = ToraParams

    def vector_field(self, x, u, p, ns):
        pos, vel, theta, omega = x
        me_cos = p.m * p.e * ns.cos(theta)
        det = (p.M + p.m) * (p.I_p + p.m * p.e * p.e) - me_cos * me_cos
        cart = p.m * p.e * omega * omega * ns.sin(theta) - p.k * pos  # force on the cart
        x_ddot = ((p.I_p + p.m * p.e * p.e) * cart - me_cos * u) / det
        theta_ddot = ((p.M + p.m) * u - me_cos * cart) / det
        return (vel, x_ddot, omega, theta_ddot)

    def output(self, x, p=None, ns=np):
        p = self.params if p is None else p
        return x[0] + p.m * p.e * ns.sin(x[2]) / (p.M + p.m)

    @cached_property
    def constraints(self):
        rule = "|theta| < pi/2"
        return (
            Constraint.symmetric(
                "proof mass on the cart's near side", rule, "theta", "rad", 2, np.pi / 2
            ),
        )
