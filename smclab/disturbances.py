"""Disturbances as data: what both simulator backends can evaluate.

:func:`smclab.simulate` accepts any function of ``t`` as a disturbance; the
compiled backend (``backend="numba"``) cannot call Python, so it takes a
number, one number per run, or a :class:`Sinusoid`, whose values it reads and
whose formula (:func:`~smclab.reference.sinusoid`) it compiles. With the numpy
backend a Sinusoid is simply called. Every value may be one per run (an array
of shape ``(N,)``). It is the class of :mod:`smclab.reference` (a sinusoidal
reference is the same description), here under the name a disturbance is
looked for.
"""

from __future__ import annotations

from .reference import Sinusoid, sinusoid

__all__ = ["Sinusoid", "sinusoid"]
