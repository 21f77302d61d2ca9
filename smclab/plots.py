"""Thesis-style figures of simulation results and of closed-loop poles.

Every function returns its :class:`matplotlib.figure.Figure` and takes an
explicit ``figsize``, so notebooks print the same ``<Figure size ...>`` text
on every run (nbval compares it).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["plot_response", "plot_poles"]

_SIGNALS = {
    "y": ("output", None),
    "sigma": (r"$\sigma$", "-"),
    "u": ("control", None),
}


def _as_dict(results):
    if isinstance(results, dict):
        return results
    return {getattr(results.law, "name", "run"): results}


def plot_response(results, signals=("y", "sigma", "u"), *, reference=True, tlim=None,
                  figsize=(8.0, 6.0), title=None):
    """Output, sliding variable and control of one or several single-run results.

    Parameters
    ----------
    results : SimulationResult or dict of label -> SimulationResult
    signals : sequence of {"y", "sigma", "u"} or state names
        One panel each, top to bottom.
    reference : bool, default True
        Draw ``r_d(t)`` on the output panel.
    tlim : (float, float), optional
        Time window (a zoom like Figs. 4.5 and 5.10).
    figsize : (float, float)
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = _as_dict(results)
    first = next(iter(results.values()))
    plant = first.plant
    fig, axes = plt.subplots(len(signals), 1, sharex=True, figsize=figsize,
                             layout="constrained", squeeze=False)
    axes = axes[:, 0]
    for ax, sig in zip(axes, signals):
        for label, res in results.items():
            if res.n_runs is not None:
                raise ValueError(f"plot_response: {label!r} is a batch; pass res.run(i)")
            ax.plot(res.t, _signal(res, sig), label=label, lw=1.0,
                    drawstyle="steps-post" if sig == "u" else "default")
        ax.set_ylabel(_ylabel(plant, sig))
        ax.grid(True, alpha=0.3)
        if sig == "y" and reference:
            ax.plot(first.t, first.reference, "k--", lw=1.0, label=r"$r_d$")
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    if tlim is not None:
        axes[-1].set_xlim(*tlim)
    if title:
        fig.suptitle(title)
    return fig


def _signal(res, sig):
    if sig == "y":
        return res.y
    if sig == "sigma":
        return res.sigma
    if sig == "u":
        return res.u
    names = res.plant.state_names
    if sig in names:
        return res.x[names.index(sig)]
    raise ValueError(f"plot_response: unknown signal {sig!r}; use 'y', 'sigma', 'u' or "
                     f"one of the states {names}")


def _ylabel(plant, sig):
    if sig == "y":
        i = plant.state_names.index(plant.output_name) if plant.output_name in \
            plant.state_names else None
        unit = plant.state_units[i] if i is not None else "-"
        return f"{plant.output_name} ({unit})"
    if sig == "u":
        return f"{plant.input_name}"
    if sig == "sigma":
        return r"$\sigma$"
    i = plant.state_names.index(sig)
    return f"{sig} ({plant.state_units[i]})"


def plot_poles(laws, *, figsize=(6.0, 4.5), title="nominal closed-loop poles"):
    """Pole map of the nominal closed loops of several laws.

    Parameters
    ----------
    laws : dict of label -> Law
        Each law's :meth:`~smclab.laws.base.Law.poles`.

    Returns
    -------
    matplotlib.figure.Figure
        Unstable poles (Re >= 0) are drawn as filled markers on a shaded
        right half-plane.
    """
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    markers = "oxs^vD<>p*"
    for (label, law), mk in zip(laws.items(), markers * 3):
        p = np.asarray(law.poles())
        state = "Hurwitz" if law.is_hurwitz else "NOT Hurwitz"
        ax.plot(p.real, p.imag, mk, ms=8, mfc="none" if law.is_hurwitz else None,
                label=f"{label} ({state})")
    ax.axvline(0, color="k", lw=0.8)
    ax.axhline(0, color="k", lw=0.5)
    lo, hi = ax.get_xlim()
    ax.axvspan(0, max(hi, 0.1 * abs(lo)), color="tab:red", alpha=0.08)
    ax.set_xlabel("Re(s)")
    ax.set_ylabel("Im(s)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig
