"""One chunk of a sweep: its runs simulated in batched calls, reduced to metrics.

:func:`run_chunk` is what a Dask task runs on a worker. It keeps no
trajectory: what it returns is a few numbers per run (:func:`fields`: the sweep's
metrics, by default those of :data:`smclab.metrics.METRICS` that apply to a sweep, and how
the run ended), so a chunk's memory is its trajectories while it runs and its metrics after.
"""

from __future__ import annotations

import copy
from functools import cached_property

import numpy as np

from .. import metrics
from ..disturbances import Pulse, Sinusoid
from ..simulation.result import STOP_CODES
from ..simulator import simulate
from .spec import sensor_for

__all__ = ["run_chunk", "fields", "STATUS_CODES", "T_STOP", "simulate_point", "with_params"]

#: Status codes as stored (int8) and as shown in the Dataset: how a run can end, and a
#: grid point whose law refuses its gains.
STATUS_CODES = (*STOP_CODES, "invalid")

#: The float a sweep records of each run besides its metrics: ``attrs`` of its variable.
T_STOP = {
    "long_name": "stop time",
    "units": "s",
    "description": "time at which the run was stopped (NaN if it finished)",
}


def fields(spec):
    """The float results of each run, in order: the sweep's metrics, then ``t_stop``.

    Parameters
    ----------
    spec : SweepSpec

    Returns
    -------
    tuple of str
        The names of ``spec.metrics`` and ``"t_stop"``.
    """
    return (*(m.name for m in spec.metrics), "t_stop")


def run_chunk(spec, start, stop):
    """Simulate runs ``start:stop`` of `spec` (computed order) and measure them.

    Parameters
    ----------
    spec : SweepSpec
    start, stop : int

    Returns
    -------
    dict of str -> ndarray
        Every name of :func:`fields` (float, one per run), ``status`` (int8
        index into :data:`STATUS_CODES`) and ``reason`` (str).
    """
    n = stop - start
    out = {name: np.full(n, np.nan) for name in fields(spec)}
    out["status"] = np.zeros(n, dtype=np.int8)
    out["reason"] = np.full(n, "", dtype=object)
    values = spec.values(start, stop)
    for a, b in spec.layout.groups(start, stop):
        sel = slice(a - start, b - start)
        run_values = {name: v[sel] for name, v in values.items()}
        _run_group(spec, run_values, spec.draw_of(a), {name: v[sel] for name, v in out.items()})
    out["reason"] = out["reason"].astype(str)
    return out


def _call_arguments(spec, values, draw):
    """The law, plant, controller model, x0 and simulate keywords for runs sharing one call
    (whose first run is draw `draw`)."""
    knobs = spec.knobs
    first = {name: float(v[0]) for name, v in values.items()}
    law_values = {knobs[n].key: v for n, v in first.items() if knobs[n].kind == "law"}
    law = spec.law.with_gains(**law_values)  # may raise: the point is invalid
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
    steps = {knobs[nm].key: v for nm, v in first.items() if knobs[nm].kind == "sensor"}
    scale = first.get("noise.scale", 1.0)
    block = None if spec.noise is None else draw // spec.noise.block
    kwargs = dict(
        Ts=sim["Ts"],
        u_max=sim["u_max"],
        substeps=spec.substeps,
        controller_model=model,
        gamma_min=spec.gamma_min,
        divergence_bound=spec.divergence_bound,
        backend=spec.backend,
        record_every=spec.record_every,
        disturbance=_disturbance(spec, values, knobs),
        sensor=sensor_for(spec.sensor, sim["Ts"], spec.noise, block, scale, steps),
    )
    return law, plant, x0, kwargs


def _disturbance(spec, values, knobs):
    """The call's disturbance: the sweep's, with the values of its disturbance knobs."""
    d = spec.disturbance
    pulse = d if isinstance(d, Pulse) else None
    base = pulse.base if pulse is not None else d
    fields = {knobs[nm].key: v for nm, v in values.items() if knobs[nm].kind == "disturbance"}
    if "value" in fields:
        base = np.asarray(fields["value"], dtype=float)
    elif fields:
        base = Sinusoid(
            **{**dict(zip(("amplitude", "omega", "offset", "phase"), base.values())), **fields}
        )
    if pulse is None:
        return base
    given = {knobs[nm].key: v for nm, v in values.items() if knobs[nm].kind == "pulse"}
    window = {name: given.get(name, getattr(pulse, name)) for name in ("value", "start", "stop")}
    return Pulse(**window, base=base)


def with_params(plant, params):
    """A copy of `plant` with parameter set `params` (batched or not).

    As :meth:`smclab.Model.take` does for a subset of runs: the model's other
    settings (``full``, ``friction``) are kept and the values cached from the
    old parameters dropped; the symbolic work is shared.

    Parameters
    ----------
    plant : Model
    params : ParameterSet
        Of the plant's class; arrays of N values for a batch.

    Returns
    -------
    Model
    """
    new = copy.copy(plant)
    new._params = params
    for name in list(new.__dict__):
        if name not in ("equations", "symbolic") and isinstance(
            getattr(type(new), name, None), cached_property
        ):
            del new.__dict__[name]
    return new


def _run_group(spec, values, draw, out):
    """Simulate the runs of one call (all sharing the law, Ts, sensor) into the views `out`."""
    try:
        law, plant, x0, kwargs = _call_arguments(spec, values, draw)
    except (ValueError, TypeError) as err:  # the law (or a parameter) refuses the point
        out["status"][:] = STATUS_CODES.index("invalid")
        out["reason"][:] = str(err)
        return
    res = simulate(plant, law, x0, spec.t_final, **kwargs)
    for i, s in enumerate(res.status):
        if not s.ok:
            out["status"][i] = STATUS_CODES.index(s.code)
            out["reason"][i] = s.reason
            out["t_stop"][i] = s.t
    for name, v in metrics.measure(res, spec.metrics, window=spec.window).items():
        out[name][:] = v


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
    law, plant, x0, kwargs = _call_arguments(spec, values, spec.draw_of(start))
    return simulate(plant, law, x0, spec.t_final, **kwargs)
