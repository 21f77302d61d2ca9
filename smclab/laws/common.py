"""The surface and its derivative, shared by the laws built on (5.6)."""

from __future__ import annotations


def surface(c, e):
    """``sigma0 = c_1 e_1 + ... + c_(n-1) e_(n-1) + e_n`` (5.6), and the known part
    of its derivative without the last error's rate, ``c_1 e_2 + ... + c_(n-1) e_n``."""
    m = c.size
    return c @ e[:m] + e[m], c @ e[1 : m + 1]
