"""Simple pendulum (3.8): ``m l^2 theta'' + m g l sin(theta) = rho``."""

from __future__ import annotations

import numpy as np

from ..params import PendulumParams
from .base import Model

__all__ = ["Pendulum"]


class Pendulum(Model):
    """The torque-driven simple pendulum of Section 3.1, state ``(theta, theta')``.

    ``theta = 0`` hangs down. The output is ``theta``, of relative degree 2, with
    ``phi = -(g/l) sin(theta)`` and ``gamma = 1/(m l^2)``. Note that (3.9) prints
    ``+(g/l) sin x1``; (3.8), (3.12) and (3.32) have the minus sign used here.

    Parameters
    ----------
    params : PendulumParams, optional
        Default: ``data/pendulum_params.csv`` (values chosen by smclab; the
        thesis gives none).
    """

    state_names = ("theta", "theta_dot")
    state_units = ("rad", "rad/s")
    input_name = "rho"
    output_name = "theta"
    params_class = PendulumParams

    def vector_field(self, x, u, p, ns):
        theta, theta_dot = x
        return (theta_dot, -p.g / p.l * ns.sin(theta) + u / (p.m * p.l * p.l))

    def output(self, x, p=None, ns=np):
        return x[0]
