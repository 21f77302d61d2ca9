"""Module-level helpers every generated loop compiles (see :func:`codegen.module_source`)."""

from __future__ import annotations

import numpy as np

from ..reference import sinusoid

__all__ = ["HELPERS", "dot", "fill_nan"]


def dot(a, b):
    """``a @ b`` for two 1-D arrays of a few entries, as a loop (see ``codegen._LowerMatmul``).

    Parameters
    ----------
    a, b : ndarray
        Of equal length.

    Returns
    -------
    float
    """
    total = 0.0
    for i in range(a.shape[0]):
        total += a[i] * b[i]
    return total


def fill_nan(out_x, out_xi, out_u, out_sigma, out_d, out_energy, out_var, out_law, run, j, j_law):
    """NaN for run `run` from recorded sample `j` on (its law states from `j_law`).

    Parameters
    ----------
    out_x, out_xi, out_u, out_sigma, out_d, out_energy, out_var, out_law : ndarray
        The compiled loop's output buffers.
    run, j, j_law : int
        The run, and the first recorded sample of its signals and of its law states to clear.
    """
    out_x[run, j:] = np.nan
    out_xi[run, j:] = np.nan
    out_u[run, j:] = np.nan
    out_sigma[run, j:] = np.nan
    out_d[run, j:] = np.nan
    out_energy[run, j:] = np.nan
    out_var[run, j:] = np.nan
    out_law[:, run, j_law:] = np.nan


HELPERS = (dot, fill_nan, sinusoid)
