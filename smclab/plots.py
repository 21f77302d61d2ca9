"""Thesis-style figures of simulation results and of closed-loop poles.

Every function returns its :class:`matplotlib.figure.Figure` and takes an
explicit ``figsize``, so notebooks print the same ``<Figure size ...>`` text
on every run (nbval compares it).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = [
    "LAW_COLORS",
    "law_color",
    "label_color",
    "VARIANT_COLORS",
    "envelope",
    "plot_envelope",
    "plot_response",
    "plot_comparison",
    "plot_poles",
]

#: One colour per law, kept across every chapter's figures (Chapters 4-6).
LAW_COLORS = {
    "FOSMC": "tab:blue",
    "STA": "tab:orange",
    "ISMC": "tab:green",
    "FTSMC": "tab:red",
    "SSTA": "tab:purple",
    "PolePlacement": "tab:brown",
    "LQR": "tab:pink",
    "PFL": "tab:olive",
}

#: Colours of their own for labels that name a variant of a law, so that it can be told
#: apart from the law where both are overlaid (Chapter 5's pole-placed ISMC beside the
#: thesis' ISMC; an FTSMC whose terminal term matters beside one that is nearly linear).
#: :func:`label_color` looks here first; :func:`law_color` gives the law's own colour.
VARIANT_COLORS = {
    "ISMC (ours)": "tab:cyan",
    "FTSMC (terminal)": "magenta",
}

_SIGNALS = {
    "y": ("output", None),
    "sigma": (r"$\sigma$", "-"),
    "u": ("control", None),
}


def _as_dict(results):
    if isinstance(results, dict):
        return results
    return {getattr(results.law, "name", "run"): results}


def plot_response(
    results,
    signals=("y", "sigma", "u"),
    *,
    reference=True,
    tlim=None,
    figsize=(8.0, 6.0),
    title=None,
):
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
    fig, axes = plt.subplots(
        len(signals), 1, sharex=True, figsize=figsize, layout="constrained", squeeze=False
    )
    axes = axes[:, 0]
    for ax, sig in zip(axes, signals):
        for label, res in results.items():
            res.single("plot_response", label)
            ax.plot(
                res.t,
                _signal(res, sig),
                label=label,
                lw=1.0,
                drawstyle="steps-post" if sig == "u" else "default",
            )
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


def law_color(label):
    """The colour of a law, from a label such as ``"ISMC"`` or ``"ISMC (ours)"``.

    The longest key of :data:`LAW_COLORS` that starts the label wins (so
    ``"SSTA mu=3"`` is SSTA's, not STA's); None for a label of no known law
    (matplotlib's colour cycle then decides).

    Parameters
    ----------
    label : str
        A law's name, or a label that starts with one.

    Returns
    -------
    str or None
        A matplotlib colour.
    """
    keys = [k for k in LAW_COLORS if str(label).startswith(k)]
    return LAW_COLORS[max(keys, key=len)] if keys else None


def envelope(t, u, width):
    """The running range of a signal over windows of `width` seconds: what stays readable
    of an input that switches at every sample.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times, evenly spaced.
    u : array_like, shape (n_t,)
        One run's signal.
    width : float
        Window length (s); at least one sample.

    Returns
    -------
    centre, low, high, mean : ndarray
        Per window: its middle time, the signal's minimum, maximum and mean.

    Examples
    --------
    >>> t = np.arange(8) * 0.5
    >>> c, lo, hi, m = envelope(t, [1, -1, 1, -1, 2, -2, 2, -2], 1.0)
    >>> c.tolist(), lo.tolist(), hi.tolist(), m.tolist()
    ([0.25, 1.25, 2.25, 3.25], [-1.0, -1.0, -2.0, -2.0], [1.0, 1.0, 2.0, 2.0], [0.0, 0.0, 0.0, 0.0])
    """
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    if t.ndim != 1 or u.shape != t.shape or t.size < 2:
        raise ValueError(
            f"envelope: t and u must be 1-D of one length (one run), got {t.shape}, {u.shape}"
        )
    k = max(1, int(round(width / (t[1] - t[0]))))
    m = t.size // k
    blocks = u[: m * k].reshape(m, k)
    centre = t[: m * k].reshape(m, k).mean(axis=1)
    return centre, blocks.min(axis=1), blocks.max(axis=1), blocks.mean(axis=1)


def plot_envelope(ax, t, u, width, *, color=None, label=None, alpha=0.25, **line):
    """Draw a signal's :func:`envelope` on `ax`: the range shaded, the mean as a line.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    t, u, width
        As :func:`envelope`.
    color : color, optional
        Of both; default the axes' next colour.
    label : str, optional
        The mean line's label.
    alpha : float, default 0.25
        Opacity of the shaded range.
    **line
        Further properties of the mean line (``ls``, ``lw``).

    Returns
    -------
    matplotlib.lines.Line2D
        The mean line.
    """
    centre, low, high, mean = envelope(t, u, width)
    (mean_line,) = ax.plot(centre, mean, color=color, label=label, **{"lw": 1.0, **line})
    ax.fill_between(centre, low, high, color=mean_line.get_color(), alpha=alpha, lw=0)
    return mean_line


def label_color(label):
    """The colour of a label: its own in :data:`VARIANT_COLORS`, else its law's.

    Parameters
    ----------
    label : str
        A law's name or a label such as ``"ISMC (ours)"``.

    Returns
    -------
    str or None
        None for a label of no known law.

    Examples
    --------
    >>> label_color("ISMC (ours)"), label_color("ISMC (Table 5.1)")
    ('tab:cyan', 'tab:green')
    """
    return VARIANT_COLORS.get(str(label), law_color(label))


def plot_comparison(
    results,
    signal="y",
    *,
    reference=True,
    tlim=None,
    zoom=None,
    ncols=2,
    styles=None,
    figsize=None,
    title=None,
    envelope=None,
):
    """One signal of several laws: all overlaid on top, then one panel per law.

    The pattern of the thesis' comparison figures (Figs. 5.1-5.7): the overlay
    shows the ranking, the separate panels (shared axes, so amplitudes compare
    by eye) show each law's detail.

    Parameters
    ----------
    results : dict of label -> SimulationResult
        Single runs; the label picks the colour (:func:`label_color`).
    signal : {"y", "sigma", "u"} or a state name
    reference : bool, default True
        Draw ``r_d(t)`` on output panels.
    tlim : (float, float), optional
        Time window of every panel.
    zoom : (float, float), optional
        Also draw an overlay of this time window (e.g. the last seconds) beside
        the full one, with its own y-range.
    ncols : int, default 2
        Columns of the per-law grid.
    styles : dict of label -> dict, optional
        Extra line properties per label (e.g. ``{"ISMC (ours)": {"ls": "--"}}``).
    figsize : (float, float), optional
        Default: 9 wide, 2.6 per row.
    title : str, optional
    envelope : float, optional
        Draw the signal's running range over windows of this many seconds
        (:func:`plot_envelope`) instead of every sample, in the overlay and the
        per-law panels (the zoom keeps every sample; the overlay's ranges are
        fainter): an input that switches at every sample is otherwise a solid
        block of colour.

    Returns
    -------
    matplotlib.figure.Figure
        Axes: ``fig.axes[0]`` the overlay, then the zoom if any, then one per
        law in the order of ``results``.
    """
    results = _as_dict(results)
    if not results:
        raise ValueError("plot_comparison: results is empty; pass a dict of label -> result")
    for label, res in results.items():
        res.single("plot_comparison", label)
    labels = list(results)
    ncols = max(1, min(int(ncols), len(labels)))
    nrows = -(-len(labels) // ncols)
    top = (
        ["overlay"] * ncols
        if zoom is None
        else ["overlay"] * max(1, ncols - ncols // 2) + ["zoom"] * max(1, ncols // 2)
    )
    if zoom is not None and ncols == 1:
        top = ["overlay", "zoom"]
        ncols = 2
    grid = [top] + [
        [labels[r * ncols + c] if r * ncols + c < len(labels) else "." for c in range(ncols)]
        for r in range(nrows)
    ]
    if figsize is None:
        figsize = (9.0, 2.6 * (nrows + 1))
    fig, ax = plt.subplot_mosaic(grid, figsize=figsize, layout="constrained", empty_sentinel=".")
    panels = [ax[label] for label in labels]
    for axis in panels[1:]:  # shared before drawing: the limits hold every panel's data
        axis.sharex(panels[0])
        axis.sharey(panels[0])
    first = results[labels[0]]
    styles = styles or {}

    def draw(axis, label, res, window, ranged=False):
        style = {"lw": 1.0, "color": label_color(label), **styles.get(label, {})}
        if style["color"] is None:
            del style["color"]
        sel = slice(None) if window is None else (res.t >= window[0]) & (res.t <= window[1])
        if ranged:  # overlaid ranges stay readable only faint
            alpha = 0.12 if axis is ax["overlay"] else 0.3
            values = _signal(res, signal)[sel]
            plot_envelope(axis, res.t[sel], values, envelope, label=label, alpha=alpha, **style)
            return
        axis.plot(
            res.t[sel],
            _signal(res, signal)[sel],
            label=label,
            drawstyle="steps-post" if signal == "u" else "default",
            **style,
        )

    def finish(axis, window, legend):
        if signal == "y" and reference:
            sel = slice(None) if window is None else (first.t >= window[0]) & (first.t <= window[1])
            axis.plot(first.t[sel], first.reference[sel], "k--", lw=0.8, label=r"$r_d$")
        axis.grid(True, alpha=0.3)
        axis.set_xlabel("time (s)")
        axis.set_ylabel(_ylabel(first.plant, signal))
        if legend:
            axis.legend(fontsize="small", loc="best")

    ranged = envelope is not None
    for label, res in results.items():
        draw(ax["overlay"], label, res, tlim, ranged)
        if zoom is not None:
            draw(ax["zoom"], label, res, zoom)
        draw(ax[label], label, res, tlim, ranged)
    finish(ax["overlay"], tlim, legend=True)
    ax["overlay"].set_title("all laws")
    if zoom is not None:
        finish(ax["zoom"], zoom, legend=False)
        ax["zoom"].set_title(f"zoom {zoom[0]:g}-{zoom[1]:g} s")
    for label, axis in zip(labels, panels):
        finish(axis, tlim, legend=False)
        axis.set_title(label)
    if tlim is not None:
        panels[0].set_xlim(*tlim)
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
    raise ValueError(
        f"plot_response: unknown signal {sig!r}; use 'y', 'sigma', 'u' or one of the states {names}"
    )


def _ylabel(plant, sig):
    if sig == "y":
        i = (
            plant.state_names.index(plant.output_name)
            if plant.output_name in plant.state_names
            else None
        )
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
    figsize : (float, float), default (6.0, 4.5)
        Figure size (inches).
    title : str
        The axes' title.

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
        ax.plot(
            p.real,
            p.imag,
            mk,
            ms=8,
            mfc="none" if law.is_hurwitz else None,
            label=f"{label} ({state})",
        )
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
