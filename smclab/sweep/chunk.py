"""One chunk of a sweep: its runs simulated in batched calls, reduced to metrics.

:func:`run_chunk` is what a Dask task runs on a worker. It keeps no
trajectory: what it returns is a few numbers per run (:data:`METRICS`), so a
chunk's memory is its trajectories while it runs and its metrics after.
"""

from __future__ import annotations

import copy
from functools import cached_property

import numpy as np

from .. import metrics
from ..simulator import simulate
from .spec import CHATTER_MIN_FREQUENCY, METRICS, build_law

__all__ = ["run_chunk", "METRICS", "STATUS_CODES", "CHATTER_MIN_FREQUENCY", "simulate_point"]

#: Status codes as stored (int8) and as shown in the Dataset.
STATUS_CODES = ("ok", "diverged", "left domain", "singular", "invalid")


def run_chunk(spec, start, stop):
    """Simulate runs ``start:stop`` of `spec` (computed order) and measure them.

    Parameters
    ----------
    spec : SweepSpec
    start, stop : int

    Returns
    -------
    dict of str -> ndarray
        Every name of :data:`METRICS` (float, one per run), ``status`` (int8
        index into :data:`STATUS_CODES`), ``reason`` (str), plus ``chunk``
        ``(start, stop)`` is implied by the caller.
    """
    n = stop - start
    out = {name: np.full(n, np.nan) for name in METRICS}
    out["status"] = np.zeros(n, dtype=np.int8)
    out["reason"] = np.full(n, "", dtype=object)
    values = spec.values(start, stop)
    for a, b in spec.layout.groups(start, stop):
        sel = slice(a - start, b - start)
        run_values = {name: v[sel] for name, v in values.items()}
        _run_group(spec, run_values, {name: v[sel] for name, v in out.items()})
    out["reason"] = out["reason"].astype(str)
    return out


def _call_arguments(spec, values):
    """The law, plant, controller model, x0 and simulate keywords for runs sharing one call."""
    knobs = spec.knobs
    first = {name: float(v[0]) for name, v in values.items()}
    law_values = {knobs[n].key: v for n, v in first.items() if knobs[n].kind == "law"}
    law = build_law(spec.law, law_values)  # may raise: the point is invalid
    n = len(next(iter(values.values()))) if values else 1
    params = {knobs[nm].key: v for nm, v in values.items() if knobs[nm].kind == "plant"}
    plant = with_params(spec.plant, spec.plant.params.replace(**params)) if params else spec.plant
    x0 = np.repeat(spec.x0[:, None], n, axis=1)
    for name, v in values.items():
        if knobs[name].kind == "x0":
            x0[knobs[name].key] = v
    model = plant if spec.controller_model is None else spec.controller_model
    if model is not plant and model.params.batch_size is None and plant.params.batch_size:
        model = model  # a nominal controller model serves every run as it is
    sim = {"Ts": spec.Ts, "u_max": spec.u_max}
    sim.update({knobs[nm].key: v for nm, v in first.items() if knobs[nm].kind == "sim"})
    kwargs = dict(
        Ts=sim["Ts"],
        u_max=sim["u_max"],
        substeps=spec.substeps,
        controller_model=model,
        gamma_min=spec.gamma_min,
        divergence_bound=spec.divergence_bound,
        backend=spec.backend,
        disturbance=_disturbance(spec, values, knobs),
        sensor=_sensor(spec, first, knobs, sim["Ts"]),
    )
    return law, plant, x0, kwargs


def _disturbance(spec, values, knobs):
    d = spec.disturbance
    fields = {knobs[nm].key: v for nm, v in values.items() if knobs[nm].kind == "disturbance"}
    if not fields:
        return d
    if "value" in fields:
        return np.asarray(fields["value"], dtype=float)
    from ..disturbances import Sinusoid

    base = dict(zip(("amplitude", "omega", "offset", "phase"), d.values()))
    base.update(fields)
    return Sinusoid(**base)


def _sensor(spec, first, knobs, Ts):
    sensor = spec.sensor
    if not isinstance(sensor, dict):
        return sensor
    from ..sensors import rig_sensor

    arguments = dict(sensor)
    arguments.update({knobs[nm].key: v for nm, v in first.items() if knobs[nm].kind == "sensor"})
    return rig_sensor(Ts=Ts, **arguments)


def with_params(plant, params):
    """A copy of `plant` with parameter set `params` (batched or not).

    As :meth:`smclab.Model.take` does for a subset of runs: the model's other
    settings (``full``, ``friction``) are kept and the values cached from the
    old parameters dropped; the symbolic work is shared.
    """
    new = copy.copy(plant)
    new._params = params
    for name in list(new.__dict__):
        if name not in ("equations", "symbolic") and isinstance(
            getattr(type(new), name, None), cached_property
        ):
            del new.__dict__[name]
    return new


def _run_group(spec, values, out):
    """Simulate the runs of one call (all sharing the law, Ts, sensor) into the views `out`."""
    try:
        law, plant, x0, kwargs = _call_arguments(spec, values)
    except (ValueError, TypeError) as err:  # the law (or a parameter) refuses the point
        out["status"][:] = STATUS_CODES.index("invalid")
        out["reason"][:] = str(err)
        return
    res = simulate(plant, law, x0, spec.t_final, **kwargs)
    measure_into(res, spec.window, out)


def measure_into(res, window, out):
    """The metrics of a batch result `res` written into the per-run arrays of `out`."""
    statuses = res.status
    ok = np.array([s.ok for s in statuses])
    for i, s in enumerate(statuses):
        if not s.ok:
            out["status"][i] = STATUS_CODES.index(s.code)
            out["reason"][i] = s.reason
            out["t_stop"][i] = s.t
    t = res.t
    target = float(res.reference[-1])
    win = 0.1 * (t[-1] - t[0]) if window is None else float(window)
    if not ok.any():
        return
    if ok.all():  # views, no copies
        y, u, sigma = res.y, res.u, res.sigma
    else:
        y, u, sigma = res.y[ok], res.u[ok], res.sigma[ok]
    # Maxima and first crossings do not depend on the order of the operations: all runs
    # at once. Sums do: numpy may reduce a batch in another order than one run (seen for
    # the windowed mean and variation), and a run's metrics must not depend on which runs
    # share its chunk, so those are measured one run at a time.
    out["settling_time"][ok] = metrics.settling_time(t, y, target)
    out["overshoot"][ok] = metrics.overshoot(t, y, target)
    out["max_abs_u"][ok] = np.max(np.abs(u), axis=-1)
    # The steady-state window, cut here as metrics cuts it (t >= t[-1] - window): the
    # windowed metrics then select every sample of what they are given, the same numbers.
    w = t >= t[-1] - win
    tw, yw, uw = t[w], y[..., w], u[..., w]
    out["max_abs_sigma"][ok] = metrics.sigma_accuracy(tw, sigma[..., w], win)
    # chattering_spectrum's own conditions (16 samples, a peak below the Nyquist frequency):
    # a window that cannot show chattering leaves the amplitude NaN rather than fail the sweep
    spectrum = tw.size >= 16 and CHATTER_MIN_FREQUENCY < 0.5 / (tw[1] - tw[0])
    for j, i in enumerate(np.flatnonzero(ok)):
        out["steady_state_error"][i] = metrics.steady_state_error(tw, yw[j], target, win)
        out["energy"][i] = metrics.energy(t, u[j])
        out["chattering_index"][i] = metrics.chattering_index(tw, uw[j], window=win)
        if spectrum:
            out["chattering_amplitude"][i] = metrics.chattering_spectrum(
                tw, uw[j], min_frequency=CHATTER_MIN_FREQUENCY
            )[1]


def simulate_point(spec, start, stop=None):
    """The :class:`~smclab.simulation.SimulationResult` of runs ``start:stop`` (one call).

    What :func:`run_chunk` measures, with the trajectories: for looking at a
    few points of a sweep. The runs must share one simulate call.

    Parameters
    ----------
    spec : SweepSpec
        The sweep's checked specification.
    start : int
        The first run, in the sweep's order.
    stop : int, optional
        One past the last run; default ``start + 1``.

    Returns
    -------
    SimulationResult
    """
    stop = start + 1 if stop is None else stop
    groups = spec.layout.groups(start, stop)
    if len(groups) != 1:
        raise ValueError(
            f"simulate_point: runs {start}:{stop} need {len(groups)} simulate "
            "calls; take fewer runs"
        )
    values = spec.values(start, stop)
    law, plant, x0, kwargs = _call_arguments(spec, values)
    return simulate(plant, law, x0, spec.t_final, **kwargs)
