"""Performance measures of a time response, and the registry that names each one once.

The functions of arrays take the time vector and signals whose last axis is time, so
they work on one run (``(n_t,)``) or a batch (``(N, n_t)``) and return one value per
run. A response that never settles gets ``inf``, not NaN.

:data:`METRICS` is the registry: each metric's one name, unit, label, definition and
array form (a function of a :class:`~smclab.metric_registry.Response`), and where it
applies. :func:`measure` gives any of them for each run of a result (or of arrays),
:func:`tracking_metrics` the table of one response; a sweep measures those that apply
to it (``METRICS.applying("sweep")``) and the report describes results by them.

:func:`energy` and :func:`chattering_index` need every sample of the input.
They also take a :class:`~smclab.simulation.SimulationResult` instead of
``(t, u)``; for a result recorded with ``record_every > 1`` they then use the
sums the simulator accumulated at every sample, and they refuse that result's
decimated ``u`` passed as an array.
"""

from __future__ import annotations

import numpy as np

from .metric_registry import Metric, Registry, Response
from .simulation.result import record_every_of

__all__ = [
    "settling_time",
    "rise_time",
    "overshoot",
    "steady_state_error",
    "iae",
    "ise",
    "energy",
    "chattering_index",
    "chattering_peak_to_peak",
    "sigma_accuracy",
    "harmonic_fit",
    "tracking_metrics",
    "piecewise_metrics",
    "dominant_frequency",
    "chattering_spectrum",
    "measure",
    "METRICS",
    "CHATTER_MIN_FREQUENCY",
    "Response",
]

#: Chattering is looked for at or above this frequency (Hz): above the loop's bandwidth and
#: the disturbance's frequency, where what is left of the input is chattering.
CHATTER_MIN_FREQUENCY = 5.0


def _prepare(t, y):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[-1] != t.size:
        raise ValueError(
            f"time has shape {t.shape} but the signal's last axis has {y.shape[-1]} samples"
        )
    if np.any(np.isnan(y)):
        raise ValueError(
            "the signal contains NaN: the run was stopped (see its "
            "status); measure the runs that finished"
        )
    return t, y


def _window(t, start):
    return t >= (t[-1] - start if start is not None else t[0])


def settling_time(t, y, target, band=0.02, y0=None):
    """First time after which ``|y - target|`` stays within the band.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    y : array_like, shape (n_t,) or (N, n_t)
        The response, one row per run.
    target : float or array_like
        The set point (one per run if an array).
    band : float, default 0.02
        Fraction of the change ``|target - y0|`` (2 % criterion).
    y0 : float, optional
        Starting value; default ``y[..., 0]``.

    Returns
    -------
    float or ndarray
        Time measured from ``t[0]``; ``inf`` if the response has not settled
        by the end.
    """
    t, y = _prepare(t, y)
    y0 = y[..., 0] if y0 is None else np.asarray(y0, dtype=float)
    tol = band * np.abs(target - y0)
    outside = np.abs(y - target) > np.asarray(tol)[..., None]
    # index of the last sample outside the band, -1 if none
    last = np.where(outside.any(-1), y.shape[-1] - 1 - np.argmax(outside[..., ::-1], -1), -1)
    settled = last < y.shape[-1] - 1
    idx = np.minimum(last + 1, y.shape[-1] - 1)
    return np.where(settled, t[idx] - t[0], np.inf)[()]


def rise_time(t, y, target, low=0.1, high=0.9, y0=None):
    """Time to go from ``low`` to ``high`` of the change ``target - y0``.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    y : array_like, shape (n_t,) or (N, n_t)
        The response, one row per run.
    target : float or array_like
        The set point.
    low, high : float, default 0.1 and 0.9
        Fractions of the change that start and end the rise.
    y0 : float, optional
        Starting value; default ``y[..., 0]``.

    Returns
    -------
    float or ndarray
        Seconds; ``inf`` where the response never reaches ``high``.
    """
    t, y = _prepare(t, y)
    y0 = y[..., 0] if y0 is None else np.asarray(y0, dtype=float)
    progress = (y - y0[..., None]) / (target - y0)[..., None]
    reach_lo = progress >= low
    reach_hi = progress >= high
    t_lo = t[np.argmax(reach_lo, -1)]
    t_hi = np.where(reach_hi.any(-1), t[np.argmax(reach_hi, -1)], np.inf)
    return (t_hi - t_lo)[()]


def overshoot(t, y, target, y0=None):
    """Largest excursion past the target, in percent of the change ``|target - y0|``.

    For a decreasing step (the ball going from 0.4 m to 0.22 m) the
    excursion below the target counts.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    y : array_like, shape (n_t,) or (N, n_t)
        The response, one row per run.
    target : float or array_like
        The set point.
    y0 : float, optional
        Starting value; default ``y[..., 0]``.

    Returns
    -------
    float or ndarray
        Percent, 0 for a response that never passes the target, NaN for one that
        starts at it (no step to measure against).
    """
    t, y = _prepare(t, y)
    y0 = y[..., 0] if y0 is None else np.asarray(y0, dtype=float)
    direction = np.sign(target - y0)
    past = (y - target) * direction[..., None]
    step = np.abs(target - y0)
    with np.errstate(invalid="ignore", divide="ignore"):  # a zero step: NaN, said above
        percent = 100 * np.maximum(past.max(-1), 0) / step
    return np.where(step > 0, percent, np.nan)[()]


def steady_state_error(t, y, target, window=None):
    """Mean ``|y - target|`` over the last ``window`` seconds (default: last 10 %).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    y : array_like, shape (n_t,) or (N, n_t)
        The response, one row per run.
    target : float or array_like
        The set point.
    window : float, optional
        Length of the steady-state window (s).

    Returns
    -------
    float or ndarray
        In the output's unit.
    """
    t, y = _prepare(t, y)
    window = 0.1 * (t[-1] - t[0]) if window is None else window
    sel = _window(t, window)
    err = y[..., sel] - np.asarray(target, dtype=float)[..., None]
    return np.mean(np.abs(err), -1)[()]


def iae(t, e):
    """Integral of the absolute error ``int |e| dt`` (trapezoidal rule).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    e : array_like, shape (n_t,) or (N, n_t)
        The error, one row per run.

    Returns
    -------
    float or ndarray
        The error's unit times seconds.
    """
    t, e = _prepare(t, e)
    return np.trapezoid(np.abs(e), t, axis=-1)[()]


def ise(t, e):
    """Integral of the squared error ``int e^2 dt`` (trapezoidal rule).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    e : array_like, shape (n_t,) or (N, n_t)
        The error, one row per run.

    Returns
    -------
    float or ndarray
        The error's unit squared times seconds.
    """
    t, e = _prepare(t, e)
    return np.trapezoid(e * e, t, axis=-1)[()]


def _every_sample(fn, t, u):
    """``(t, u)`` from arrays or a result; refuse a decimated input given as an array."""
    if u is None:
        if not hasattr(t, "u"):
            raise TypeError(
                f"{fn}: give the times and the input, {fn}(t, u), or a SimulationResult, {fn}(res)"
            )
        return t.t, t.u
    m = record_every_of(u)
    if m > 1:
        raise ValueError(
            f"{fn}: u was recorded every {m} samples (record_every = {m}), and "
            f"{fn} needs every sample; pass the result itself, "
            f"metrics.{fn}(res, ...), which uses the sums accumulated at every "
            "sample, or simulate with record_every=1"
        )
    return t, u


def energy(t, u=None, t_end=None):
    """Control energy criterion (5.51), ``J = int_0^t_end u^2 dt``.

    ``u`` is held between samples (zero-order hold), so the integral is the
    exact sum ``sum u_k^2 (t_(k+1) - t_k)``.

    Parameters
    ----------
    t : array_like or SimulationResult
        Sample times; or a result, whose ``t`` and ``u`` are used (then leave
        `u` out).
    u : array_like, optional
        The held input.
    t_end : float, optional
        Integrate up to the last sample at or before ``t_end``.

    Returns
    -------
    float or ndarray
        One per run, the input's unit squared times seconds.

    Raises
    ------
    ValueError
        For a signal with NaN (a stopped run); for the ``u`` of a result
        recorded with ``record_every > 1`` given as an array; for such a
        result, when ``t_end`` is not a recorded sample time.
    """
    if u is None and getattr(t, "record_every", 1) > 1:
        return _summed(t, "u_energy", "energy", t_end, "t_end")
    t, u = _prepare(*_every_sample("energy", t, u))
    if t_end is not None:
        keep = t <= t_end + 1e-12
        t, u = t[keep], u[..., keep]
    return np.sum(u[..., :-1] ** 2 * np.diff(t), -1)[()]


def chattering_index(t, u=None, window=None):
    """Total variation of ``u`` per second, ``sum |u_(k+1) - u_k| / T``.

    Over the last ``window`` seconds if given (the sliding phase), else the
    whole response. First-order SMC switching between ``+-K`` every sample
    scores about ``2 K / Ts``; a continuous control scores its mean slope.

    Parameters
    ----------
    t : array_like or SimulationResult
        Sample times; or a result (then leave `u` out), see :func:`energy`.
    u : array_like, optional
        The held input.
    window : float, optional
        Length (s) of the window at the end of the run; default the whole run.

    Returns
    -------
    float or ndarray
        One per run, the input's unit per second.

    Raises
    ------
    ValueError
        As :func:`energy`; for a decimated result, when the window does not
        start at a recorded sample.
    """
    if u is None and getattr(t, "record_every", 1) > 1:
        return _summed(t, "u_variation", "chattering_index", window, "window")
    t, u = _prepare(*_every_sample("chattering_index", t, u))
    sel = _window(t, window)
    ts, us = t[sel], u[..., sel]
    return (np.sum(np.abs(np.diff(us, axis=-1)), -1) / (ts[-1] - ts[0]))[()]


def _summed(result, field, fn, limit, name):
    """Energy or chattering index of a decimated result, from the sums of every sample.

    The samples the full-rate formula would use are found on the full-rate
    grid ``t0 + k Ts``; the recorded sums give the exact value when its end
    (energy) or start (chattering index) is a recorded sample.
    """
    m, t_rec = result.record_every, result.t
    _, sums = _prepare(t_rec, getattr(result, field))
    grid = t_rec[0] + result.Ts * np.arange((t_rec.size - 1) * m + 1)
    if fn == "energy":
        k = grid.size - 1 if limit is None else int(np.flatnonzero(grid <= limit + 1e-12)[-1])
    else:
        k = int(np.argmax(_window(grid, limit)))
    if k % m:
        raise ValueError(
            f"{fn}: {name} = {limit:g} s puts the limit of the sum at "
            f"t = {grid[k]:g} s, between the samples recorded every {m} "
            f"(record_every = {m}); choose a recorded time or simulate with "
            "record_every=1"
        )
    j = k // m
    if fn == "energy":
        return sums[..., j][()]
    return ((sums[..., -1] - sums[..., j]) / (grid[-1] - grid[k]))[()]


def chattering_peak_to_peak(t, u, window=None, smooth=0.1):
    """The 1-99 % peak-to-peak of ``u`` about its moving average.

    Twice the "+-0.07" kind of number read off a zoomed control plot (Fig. 4.14):
    the moving average over ``smooth`` seconds removes the slow part of the
    control, and percentiles ignore isolated spikes.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    u : array_like, shape (n_t,) or (N, n_t)
        The input, one row per run.
    window : float, optional
        Measure over the last ``window`` seconds (default: whole response).
    smooth : float, default 0.1
        Length (s) of the moving average.

    Returns
    -------
    float or ndarray
        In the input's unit.
    """
    t, u = _prepare(t, u)
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(smooth / dt)))
    kernel = np.ones(n) / n
    fast = u - np.apply_along_axis(np.convolve, -1, u, kernel, mode="same")
    sel = _window(t, window) & (t <= t[-1] - smooth) & (t >= t[0] + smooth)
    hi = np.percentile(fast[..., sel], 99, axis=-1)
    lo = np.percentile(fast[..., sel], 1, axis=-1)
    return (hi - lo)[()]


def harmonic_fit(t, y, omega):
    """Least-squares ``y ~ offset + amplitude sin(omega t + phase)``.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    y : array_like, shape (n_t,)
        One run's signal.
    omega : float
        The frequency fitted (rad/s).

    Returns
    -------
    amplitude, phase, offset : float
        Phase in radians. Dividing by a sinusoidal reference's amplitude and
        subtracting its phase gives the loop's gain and lag at ``omega``.
    """
    t, y = _prepare(t, y)
    if np.ndim(y) != 1:
        raise ValueError("harmonic_fit: pass one run (a 1-D signal)")
    basis = np.stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)], axis=1)
    a, b, offset = np.linalg.lstsq(basis, y, rcond=None)[0]
    return float(np.hypot(a, b)), float(np.arctan2(b, a)), float(offset)


def sigma_accuracy(t, sigma, window=None):
    """Steady-state sliding accuracy ``max |sigma|`` over the last ``window`` s
    (default: last 10 % of the response).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times (s).
    sigma : array_like, shape (n_t,) or (N, n_t)
        The sliding variable, one row per run.
    window : float, optional
        Length of the window (s).

    Returns
    -------
    float or ndarray
        In the sliding variable's unit.
    """
    t, sigma = _prepare(t, sigma)
    window = 0.1 * (t[-1] - t[0]) if window is None else window
    return np.max(np.abs(sigma[..., _window(t, window)]), -1)[()]


def tracking_metrics(result, target=None, window=None):
    """The standard table of a set-point response: the metrics of :data:`METRICS` that apply
    to one run (``METRICS.applying("run")``).

    Parameters
    ----------
    result : SimulationResult
        A single run that finished.
    target : float, optional
        The set point; default the reference's final value.
    window : float, optional
        Length of the steady-state window (s) for the steady-state error,
        chattering index and max ``|sigma|``; default the last 10 %.

    Returns
    -------
    dict
        The registry's names: settling_time, rise_time, overshoot, steady_state_error,
        iae, energy, chattering_index, max_abs_sigma.
    """
    result.single("tracking_metrics")
    if not result.status.ok:
        raise ValueError(f"tracking_metrics: the run was stopped ({result.status})")
    return measure(result, METRICS.applying("run"), target=target, window=window)


def piecewise_metrics(result, times, levels, band=0.02, window=2.0):
    """Settling time, overshoot and steady-state error of each step of a
    piecewise-constant reference (the square wave (4.55)).

    Parameters
    ----------
    result : SimulationResult
        A single run that finished.
    times, levels : sequence of float
        Switching times and levels, as given to :class:`smclab.Piecewise`.
    band : float, default 0.02
        Settling band as a fraction of each step.
    window : float, default 2.0
        Steady-state window (s) at the end of each step.

    Returns
    -------
    list of dict
        One per step that lies inside the response: ``from``, ``to``,
        ``settling_time`` (from the step's start), ``overshoot`` (%),
        ``steady_state_error``: the registry's names.
    """
    result.single("piecewise_metrics")
    if not result.status.ok:
        raise ValueError(f"piecewise_metrics: the run was stopped ({result.status})")
    edges = [*times, result.t[-1] + result.Ts]
    steps = []
    for i, level in enumerate(levels):
        sel = (result.t >= edges[i]) & (result.t < edges[i + 1])
        if sel.sum() < 2:
            continue
        t, y = result.t[sel], result.y[sel]
        y0 = float(y[0])
        steps.append(
            {
                "from": y0,
                "to": float(level),
                "settling_time": float(settling_time(t, y, level, band=band, y0=y0)),
                "overshoot": float(overshoot(t, y, level, y0=y0)),
                "steady_state_error": float(steady_state_error(t, y, level, window=window)),
            }
        )
    return steps


def dominant_frequency(t, u, window=None, nperseg=1024):
    """Frequency of the largest peak of the input's power spectrum (Welch's method).

    The chattering frequency of a sliding-mode input: the signal over the last
    ``window`` seconds is split into segments of ``nperseg`` samples, each
    linearly detrended (so the slow equivalent control does not dominate) and
    windowed (Hann), and their periodograms averaged
    (:func:`scipy.signal.welch`). The zero-frequency bin is skipped.

    Parameters
    ----------
    t : array_like
        Sample times, evenly spaced.
    u : array_like
        The signal, time on its last axis (one run or a batch).
    window : float, optional
        Analyse the last ``window`` seconds (the sliding phase); default the
        whole signal.
    nperseg : int, default 1024
        Segment length, at most the number of samples analysed. The
        frequency resolution is ``1 / (nperseg Ts)``.

    Returns
    -------
    float or ndarray
        Hz. A first-order sliding mode switching at every sample gives the
        Nyquist frequency ``1 / (2 Ts)``.

    Raises
    ------
    ValueError
        For NaN (a stopped run), uneven sampling, fewer than 16 samples in the
        window, or a bad ``nperseg``.
    """
    f, p, _, _ = _welch("dominant_frequency", t, u, window, nperseg)
    return f[1:][np.argmax(p[..., 1:], axis=-1)][()]


def _welch(fn, t, u, window, nperseg):
    """Welch's power spectral density of the last `window` seconds: ``(f, p, dt, shape)``.

    Segments of `nperseg` samples, linearly detrended (so that the slow equivalent
    control does not dominate), Hann-windowed, their periodograms averaged.
    """
    from scipy.signal import welch  # on first use: `import smclab` stays light

    t, u = _prepare(t, u)
    sel = _window(t, window)
    ts, us = t[sel], u[..., sel]
    if ts.size < 16:
        raise ValueError(f"{fn}: window = {window!r} s leaves {ts.size} samples; needs at least 16")
    dt = np.diff(ts)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0.0):
        raise ValueError(f"{fn}: t must be evenly spaced (a fixed-step run)")
    if isinstance(nperseg, bool) or int(nperseg) != nperseg or nperseg < 16:
        raise ValueError(f"{fn}: nperseg = {nperseg!r} must be an integer >= 16")
    f, p = welch(us, fs=1.0 / dt[0], nperseg=min(int(nperseg), ts.size), detrend="linear", axis=-1)
    return f, p, dt[0], np.shape(us)[:-1]


def chattering_spectrum(t, u, window=None, nperseg=1024, min_frequency=0.0, bins=2):
    """Frequency and amplitude of the largest peak of the input's spectrum (Welch's method).

    The chattering of a sliding-mode input as one number in the input's unit: the
    amplitude of the sinusoid at its dominant frequency. The spectrum is
    :func:`dominant_frequency`'s (segments of `nperseg` samples, linearly detrended,
    Hann window, averaged), as a power spectral density; the power within `bins` bins
    either side of the peak (the Hann window's main lobe), times the bin width, is the
    tone's power ``P``, and its amplitude ``sqrt(2 P)``. A tone between bins loses
    nothing (the lobe is summed); a square wave of amplitude ``a`` gives its
    fundamental, ``4 a / pi``. At the Nyquist frequency a sampled input that switches
    by ``+-a`` at every sample, ``a (-1)^k``, has all its power ``a^2`` there (not the
    ``a^2 / 2`` of a sinusoid), so for a peak within `bins` bins of the Nyquist
    frequency the band runs from `bins` bins below the peak up to it and the amplitude
    is ``sqrt(P)``: an input that switches at nearly every sample gives the amplitude
    of its switching, not ``sqrt(2)`` times it (a sinusoid that close to the Nyquist
    frequency reads ``sqrt(2)`` too low).

    Parameters
    ----------
    t : array_like
        Sample times, evenly spaced.
    u : array_like
        The signal, time on its last axis (one run or a batch).
    window : float, optional
        Analyse the last `window` seconds; default the whole signal.
    nperseg : int, default 1024
        Segment length (see :func:`dominant_frequency`).
    min_frequency : float, default 0.0
        Look for the peak at or above this frequency (Hz) only, e.g. above the loop's
        bandwidth and the disturbance's frequency, where what is left is chattering.
        The zero-frequency bin is always skipped.
    bins : int, default 2
        Bins either side of the peak summed into its power.

    Returns
    -------
    frequency : float or ndarray
        Hz.
    amplitude : float or ndarray
        In the signal's unit.

    Raises
    ------
    ValueError
        As :func:`dominant_frequency`; for a `min_frequency` at or above the Nyquist
        frequency.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(5001) * 1e-3
    >>> f, a = chattering_spectrum(t, 2.0 + 3.0 * np.sin(2 * np.pi * 83.3 * t))
    >>> round(float(f)), round(float(a), 2)
    (83, 3.0)
    >>> f, a = chattering_spectrum(t, 112.0 * (-1.0) ** np.arange(t.size))
    >>> float(f), round(float(a), 6)
    (500.0, 112.0)
    """
    f, p, dt, shape = _welch("chattering_spectrum", t, u, window, nperseg)
    usable = np.flatnonzero((f >= min_frequency) & (f > 0))
    if usable.size == 0:
        raise ValueError(
            f"chattering_spectrum: min_frequency = {min_frequency!r} Hz leaves no frequency "
            f"below the Nyquist frequency {f[-1]:g} Hz"
        )
    p = np.atleast_2d(p)
    peak = usable[np.argmax(p[:, usable], axis=-1)]
    df = f[1] - f[0]
    nyquist = (abs(2 * f[-1] * dt - 1) < 1e-9) & (peak >= f.size - 1 - bins)
    ends = np.where(nyquist, f.size, peak + bins + 1)
    power = np.array([row[max(1, j - bins) : e].sum() * df for row, j, e in zip(p, peak, ends)])
    amplitude = np.sqrt(np.where(nyquist, 1.0, 2.0) * power)
    return f[peak].reshape(shape)[()], amplitude.reshape(shape)[()]


# -- the registry ---------------------------------------------------------------------------
def _chattering_tone(r):
    """``(frequency, amplitude)`` of the steady-state window's spectral peak (see
    :func:`chattering_spectrum`), NaN where the window cannot show one: fewer than 16
    samples, or a Nyquist frequency at or below :data:`CHATTER_MIN_FREQUENCY`. Computed
    once per response: the amplitude and the frequency share it."""
    return r.memo("tone", lambda: _tone(r.ts, _full_rate("chattering_amplitude", r.us)))


def _tone(t, u):
    if t.size < 16 or CHATTER_MIN_FREQUENCY >= 0.5 / (t[1] - t[0]):
        return np.nan, np.nan
    return chattering_spectrum(t, u, min_frequency=CHATTER_MIN_FREQUENCY)


def _full_rate(fn, u):
    """`u`, or a ValueError if it was recorded every ``m > 1`` samples: `fn` needs them all."""
    m = record_every_of(u)
    if m > 1:
        raise ValueError(
            f"{fn}: u was recorded every {m} samples (record_every = {m}), and {fn} needs "
            "every sample; simulate with record_every=1"
        )
    return u


def _energy(r):
    """:func:`energy` of the response's input: from a decimated result's sums, or of ``u``."""
    return energy(r.source) if r.source is not None else energy(r.t, r.u)


def _chattering_index(r):
    """:func:`chattering_index` over the steady-state window, as :func:`_energy` takes ``u``."""
    if r.source is not None:
        return chattering_index(r.source, window=r.window)
    return chattering_index(r.ts, r.us, window=r.window)


_RUN, _BATCH, _SWEEP = "run", "batch", "sweep"
_STEADY = "over the steady-state window"

#: Every metric, defined once: ``Metric(name, units, long_name, description, array form,
#: applies, per_run=False)`` (see :class:`~smclab.metric_registry.Metric`).
# fmt: off
METRICS = Registry(
    Metric("settling_time", "s", "settling time",
           "time after which |y - target| stays within 2 % of the step |target - y(0)| "
           "(inf if it never does)",
           lambda r: settling_time(r.t, r.y, r.target), {_RUN, _BATCH, _SWEEP}),
    Metric("rise_time", "s", "rise time",
           "time from 10 % to 90 % of the step (inf if y never reaches 90 %)",
           lambda r: rise_time(r.t, r.y, r.target), {_RUN, _BATCH}),
    Metric("overshoot", "%", "overshoot",
           "largest excursion of y past the target, in percent of the step",
           lambda r: overshoot(r.t, r.y, r.target), {_RUN, _BATCH, _SWEEP}),
    Metric("steady_state_error", "{y}", "steady-state error", f"mean |y - target| {_STEADY}",
           lambda r: steady_state_error(r.ts, r.ys, r.target, r.window), {_RUN, _BATCH, _SWEEP},
           per_run=True),
    Metric("iae", "{y} s", "IAE", "integral of |y - r_d| dt over the run (trapezoidal rule)",
           lambda r: iae(r.t, r.y - r.reference), {_RUN, _BATCH}, per_run=True),
    Metric("ise", "{y}^2 s", "ISE", "integral of (y - r_d)^2 dt over the run (trapezoidal rule)",
           lambda r: ise(r.t, r.y - r.reference), {_BATCH}, per_run=True),
    Metric("energy", "{u}^2 s", "control energy",
           "control energy J = int u^2 dt over the run (5.51), u held between samples",
           _energy, {_RUN, _BATCH, _SWEEP}, per_run=True),
    Metric("chattering_index", "{u}/s", "chattering index",
           f"total variation of u per second {_STEADY}",
           _chattering_index, {_RUN, _BATCH, _SWEEP}, per_run=True),
    Metric("chattering_amplitude", "{u}", "chattering amplitude",
           "amplitude of the largest peak of u's spectrum at or above "
           f"{CHATTER_MIN_FREQUENCY:g} Hz {_STEADY} (chattering_spectrum; NaN where the window "
           "is too short or its Nyquist frequency too low)",
           lambda r: _chattering_tone(r)[1], {_BATCH, _SWEEP}, per_run=True),
    Metric("chattering_frequency", "Hz", "chattering frequency",
           "frequency of the peak whose amplitude is chattering_amplitude",
           lambda r: _chattering_tone(r)[0], {_BATCH}, per_run=True),
    Metric("chattering_peak_to_peak", "{u}", "chattering peak-to-peak",
           f"1-99 % peak-to-peak of u about its 0.1 s moving average {_STEADY}",
           lambda r: chattering_peak_to_peak(r.t, _full_rate("chattering_peak_to_peak", r.u),
                                             window=r.window),
           {_BATCH}, per_run=True),
    Metric("max_abs_u", "{u}", "max |u|", "largest |u| over the run",
           lambda r: np.max(np.abs(r.u), axis=-1), {_BATCH, _SWEEP}),
    Metric("max_abs_sigma", "{sigma}", "max |sigma|", f"largest |sigma| {_STEADY}",
           lambda r: sigma_accuracy(r.ts, r.sigmas, r.window), {_RUN, _BATCH, _SWEEP}),
)
# fmt: on


def measure(source, names, target=None, window=None):
    """The metrics `names` (of :data:`METRICS`, or one's own) of each run of a result or arrays.

    Parameters
    ----------
    source : SimulationResult or Response
        One run or a batch; a :class:`~smclab.metric_registry.Response` holds arrays.
    names : iterable of str or Metric
        Names in :data:`METRICS`, or :class:`~smclab.metric_registry.Metric` objects (a
        specification's measures, :meth:`smclab.robustness.Specification.measures`); a
        batch needs metrics that apply to one.
    target : float, optional
        The set point; default the reference's final value (a result only).
    window : float, optional
        Length (s) of the steady-state window; default the last 10 % (a result only).

    Returns
    -------
    dict
        ``name -> value``: a float for one run, else an array over the runs with NaN
        for the runs that stopped.

    Examples
    --------
    >>> import numpy as np
    >>> from smclab.metric_registry import Response
    >>> t = np.arange(2001) * 1e-3
    >>> u = np.vstack([np.sin(2 * np.pi * 50 * t), 0.5 * np.sin(2 * np.pi * 50 * t)])
    >>> r = Response(t, np.zeros_like(u), u, np.zeros_like(u), np.zeros_like(t), 0.0, 1.0)
    >>> np.round(measure(r, ["chattering_amplitude", "max_abs_u"])["chattering_amplitude"], 3)
    array([1. , 0.5])
    """
    if isinstance(source, Response):
        response, ok = source, None
    else:
        ok = np.atleast_1d(source.ok)
        response = Response.of(source, ok, target, window) if ok.any() else None
    single = (response.n_runs if response is not None else source.n_runs) is None
    chosen = _chosen(names, None if single else _BATCH)
    if response is None:
        values = {m.name: np.full(ok.size, np.nan) for m in chosen}
    else:
        values = _evaluate(response, chosen)
    if response is not None and ok is not None and not single and not ok.all():
        for name, v in values.items():
            values[name] = np.full(ok.size, np.nan)
            values[name][ok] = v
    if single:
        return {name: float(np.asarray(v).reshape(-1)[0]) for name, v in values.items()}
    return values


def _chosen(names, where):
    """The Metric objects of `names`: registry names looked up, Metric objects as they are."""
    out = []
    for n in names:
        m = n if isinstance(n, Metric) else METRICS.select("measure", [n], where)[0]
        if where is not None and where not in m.applies:
            raise ValueError(f"measure: the metric {m.name!r} does not apply to a {where}")
        out.append(m)
    return tuple(out)


def _evaluate(r, chosen):
    """Each metric of `chosen` on response `r`: the batch at once, or run by run if per_run."""
    one_run = r.n_runs is None
    values = {
        m.name: np.asarray(m.array(r), dtype=float) for m in chosen if one_run or not m.per_run
    }
    each = [m for m in chosen if not one_run and m.per_run]
    if each:
        rows = {m.name: np.empty(r.n_runs) for m in each}
        for j in range(r.n_runs):
            run = r.run(j)
            for m in each:
                rows[m.name][j] = m.array(run)
        values.update(rows)
    return {m.name: values[m.name] for m in chosen}
