"""Small animations and frame strips of one simulated run: the ball on the beam,
and the inertia-wheel pendulum.

The beam pivots at its end ``r = 0`` (the model (4.42) has the ball's
gravity torque ``m g r cos(beta)`` and the beam's ``(L/2) M g cos(beta)``
about that point); the ball sits at distance ``r`` along it. Two entry
points:

* :func:`ball_beam_frames` - a static strip of snapshots (deterministic,
  a normal figure);
* :func:`animate_ball_beam` - a :class:`matplotlib.animation.FuncAnimation`
  whose ``to_jshtml()`` embeds in a notebook. Its HTML carries random
  element ids, so a notebook cell showing it should be tagged
  ``nbval-ignore-output``.

For the inertia-wheel pendulum, :func:`pendulum_frames` draws the same kind
of strip: the arm at ``q1`` from the upright and the wheel at its end, with a
spoke at the wheel's absolute angle ``q1 + q2``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["beam_geometry", "ball_beam_frames", "animate_ball_beam", "pendulum_frames"]


def _run(result, owner="animation", states=("r", "r_dot", "beta"), what="a ball-and-beam"):
    """``(t, x0, x2, last)`` of one run up to its last finite sample: the two positions drawn.

    Raises
    ------
    ValueError
        For a batch, a plant whose first states are not `states`, or a run
        without a finite sample, naming `owner`.
    """
    result.single(owner)
    names = result.plant.state_names
    if names[:3] != states:
        raise ValueError(f"{owner}: needs {what} result, got states {names}")
    finite = np.isfinite(result.x[0]) & np.isfinite(result.x[2])
    if not finite.any():
        raise ValueError(f"{owner}: the run has no finite samples")
    last = int(np.flatnonzero(finite)[-1])
    return result.t[: last + 1], result.x[0, : last + 1], result.x[2, : last + 1], last


def beam_geometry(r, beta, L, ball_radius=0.012):
    """End point of the beam and centre of the ball, in metres.

    Parameters
    ----------
    r, beta : float
        Ball position on the beam (m) and beam angle (rad).
    L : float
        Beam length (m).
    ball_radius : float
        Drawing radius of the ball (m), used to put it on top of the beam.

    Returns
    -------
    beam_end, ball_centre : ndarray of shape (2,)
    """
    along = np.array([np.cos(beta), np.sin(beta)])
    normal = np.array([-np.sin(beta), np.cos(beta)])
    return L * along, r * along + ball_radius * normal


def _draw_setup(ax, L, title=None):
    ax.set_aspect("equal")
    ax.set_xlim(-0.03, L + 0.03)
    ax.set_ylim(-0.2 * L, 0.2 * L)
    ax.set_xlabel("horizontal position (m)")
    ax.set_ylabel("height (m)")
    ax.plot([0], [0], "k^", ms=8)
    if title:
        ax.set_title(title, fontsize="small")


def _targets(result, ks):
    ref = np.asarray(result.reference, dtype=float)
    return ref[ks]


def ball_beam_frames(result, times, *, exaggerate=1.0, figsize=(9.0, 2.6), ball_radius=0.012):
    """Snapshots of the ball on the beam at a few instants, side by side.

    Parameters
    ----------
    result : SimulationResult
        One ball-and-beam run.
    times : sequence of float
        Instants (s); each is shown at the nearest recorded sample.
    exaggerate : float, default 1
        Factor applied to the beam angle in the drawing (the angles of a
        sliding-mode run are often a few milliradians).
    figsize : (float, float)
        Figure size (inches).
    ball_radius : float, default 0.012
        Drawing radius of the ball (m); a drawing size, not the rig's ball.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    t, r, beta, _ = _run(result)
    L = float(result.plant.params.L)
    times = list(times)
    if not times:
        raise ValueError("ball_beam_frames: give at least one time")
    fig, axes = plt.subplots(
        1, len(times), figsize=figsize, layout="constrained", squeeze=False, sharey=True
    )
    for ax, ti in zip(axes[0], times):
        k = int(np.argmin(np.abs(t - ti)))
        b = exaggerate * beta[k]
        end, ball = beam_geometry(r[k], b, L, ball_radius)
        _draw_setup(ax, L, f"t = {t[k]:.1f} s, r = {100 * r[k]:.1f} cm")
        ax.plot([0, end[0]], [0, end[1]], color="0.3", lw=4, solid_capstyle="butt")
        _, target = beam_geometry(_targets(result, k), b, L, 0.0)
        ax.plot(target[0], target[1], "v", color="tab:red", ms=7, label=r"$r_d$")
        ax.add_patch(plt.Circle(ball, ball_radius, color="tab:blue"))
        ax.label_outer()
    axes[0][0].legend(loc="upper left", fontsize="small")
    if exaggerate != 1:
        axes[0][-1].text(
            0.98,
            0.04,
            f"beam angle x {exaggerate:g}",
            transform=axes[0][-1].transAxes,
            ha="right",
            va="bottom",
            fontsize="small",
        )
    return fig


def animate_ball_beam(
    result,
    *,
    frames=30,
    exaggerate=1.0,
    figsize=(5.0, 2.4),
    dpi=60,
    ball_radius=0.012,
    interval=None,
):
    """The run as a :class:`matplotlib.animation.FuncAnimation`.

    Parameters
    ----------
    result : SimulationResult
        One ball-and-beam run (a run stopped early is shown up to its stop).
    frames : int, default 30
        Number of frames, evenly spaced over the run.
    exaggerate : float, default 1
        Factor applied to the beam angle in the drawing.
    figsize : (float, float)
        Figure size (inches).
    dpi : int, default 60
        Resolution of the frames; with ``to_jshtml()`` each frame is one
        embedded PNG, so size grows with ``frames * dpi^2``.
    ball_radius : float, default 0.012
        Drawing radius of the ball (m), as in :func:`ball_beam_frames`.
    interval : float, optional
        Milliseconds between frames; default real time compressed to ~6 s.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The figure is closed, so that a notebook shows only the animation.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    if not isinstance(frames, (int, np.integer)) or frames < 2:
        raise ValueError(f"animate_ball_beam: frames = {frames!r} must be an integer >= 2")
    t, r, beta, _ = _run(result)
    L = float(result.plant.params.L)
    ks = np.unique(np.linspace(0, t.size - 1, int(frames)).round().astype(int))
    fig, ax = plt.subplots(figsize=figsize, dpi=dpi, layout="constrained")
    _draw_setup(ax, L)
    (beam,) = ax.plot([], [], color="0.3", lw=4, solid_capstyle="butt")
    (target,) = ax.plot([], [], "v", color="tab:red", ms=7, label=r"$r_d$")
    ball = plt.Circle((0, 0), ball_radius, color="tab:blue")
    ax.add_patch(ball)
    label = ax.text(0.02, 0.92, "", transform=ax.transAxes, fontsize="small")
    ax.legend(loc="upper right", fontsize="small")

    def draw(k):
        b = exaggerate * beta[k]
        end, centre = beam_geometry(r[k], b, L, ball_radius)
        beam.set_data([0, end[0]], [0, end[1]])
        _, tgt = beam_geometry(_targets(result, k), b, L, 0.0)
        target.set_data([tgt[0]], [tgt[1]])
        ball.center = tuple(centre)
        label.set_text(f"t = {t[k]:5.1f} s   r = {100 * r[k]:5.1f} cm")
        return beam, target, ball, label

    if interval is None:
        interval = 6000.0 / len(ks)
    anim = FuncAnimation(fig, draw, frames=ks, interval=interval, blit=True)
    plt.close(fig)
    return anim


def pendulum_frames(result, times, *, figsize=(9.0, 2.2), wheel_radius=None):
    """Snapshots of an inertia-wheel pendulum run at a few instants, side by side.

    Parameters
    ----------
    result : SimulationResult
        One run of an :class:`~smclab.models.inertia_wheel.InertiaWheelPendulum`
        (a run stopped early is shown up to its stop).
    times : sequence of float
        Instants (s); each is shown at the nearest recorded sample.
    figsize : (float, float)
    wheel_radius : float, optional
        Drawing radius of the wheel (m); default a third of the arm ``l_1``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    t, q1, q2, _ = _run(
        result, "pendulum_frames", ("q1", "q1_dot", "q2"), "an inertia-wheel pendulum"
    )
    times = list(times)
    if not times:
        raise ValueError("pendulum_frames: give at least one time")
    arm = float(np.mean(result.plant.params.l_1))
    radius = arm / 3 if wheel_radius is None else float(wheel_radius)
    reach = 1.05 * (arm + radius)
    fig, axes = plt.subplots(1, len(times), figsize=figsize, layout="constrained", squeeze=False)
    for ax, ti in zip(axes[0], times):
        k = int(np.argmin(np.abs(t - ti)))
        centre = arm * np.array([np.sin(q1[k]), np.cos(q1[k])])
        spoke = centre + radius * np.array([np.sin(q1[k] + q2[k]), np.cos(q1[k] + q2[k])])
        ax.set_aspect("equal")
        ax.set(xlim=(-reach, reach), ylim=(-reach, reach), xticks=[], yticks=[])
        ax.set_title(f"t = {t[k]:.1f} s", fontsize="small")
        ax.plot([0, centre[0]], [0, centre[1]], color="0.3", lw=3)
        ax.add_patch(plt.Circle(centre, radius, fill=False, color="tab:blue", lw=2))
        ax.plot([centre[0], spoke[0]], [centre[1], spoke[1]], color="tab:blue", lw=1.5)
        ax.plot([0], [0], "ko", ms=4)
    return fig
