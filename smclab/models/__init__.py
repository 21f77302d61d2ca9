"""Plant models: one file per plant, all sharing :class:`~smclab.models.base.Model`."""

from .ball_beam import BallBeam
from .base import Constraint, Model, SymbolicModel
from .cartpole import CartPole, CartPoleParams
from .inertia_wheel import InertiaWheelPendulum
from .integrator import Integrator
from .pendulum import Pendulum
from .tora import Tora

__all__ = [
    "Model",
    "Constraint",
    "SymbolicModel",
    "BallBeam",
    "Pendulum",
    "InertiaWheelPendulum",
    "Integrator",
    "Tora",
    "CartPole",
    "CartPoleParams",
]
