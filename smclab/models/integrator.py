"""A chain of integrators: the canonical form itself, as a plant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import ParameterSet
from .base import Model

__all__ = ["Integrator"]


@dataclass(frozen=True)
class _NoParams(ParameterSet):
    @classmethod
    def from_table(cls, name=None):
        return cls()


class Integrator(Model):
    """``x1' = x2, ..., xn' = u``, output ``y = x1`` (``phi = 0``, ``gamma = 1``).

    With ``order=1`` it is the sliding-variable dynamics ``sigma' = u + d`` on
    which the super-twisting algorithms are usually studied (Section 3.2).

    Parameters
    ----------
    order : int, default 1
        Number of integrators (the relative degree), at least 1.
    """

    input_name = "u"
    output_name = "y"
    params_class = _NoParams

    def __init__(self, order=1):
        if not isinstance(order, (int, np.integer)) or order < 1:
            raise ValueError(f"Integrator: order = {order!r} must be an integer >= 1")
        self.order = int(order)
        self.state_names = tuple(f"x{i}" for i in range(1, self.order + 1))
        self.state_units = ("-",) * self.order
        super().__init__()

    def vector_field(self, x, u, p, ns):
        return tuple(x[1:]) + (u,)

    def output(self, x, p=None, ns=np):
        return x[0]

    def __repr__(self):
        return f"Integrator(order={self.order})"
