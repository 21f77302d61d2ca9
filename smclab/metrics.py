"""Performance measures of a time response.

All functions take the time vector and signals whose last axis is time, so
they work on one run (``(n_t,)``) or a batch (``(N, n_t)``) and return one
value per run. A response that never settles gets ``inf``, not NaN.

:func:`energy` and :func:`chattering_index` need every sample of the input.
They also take a :class:`~smclab.simulation.SimulationResult` instead of
``(t, u)``; for a result recorded with ``record_every > 1`` they then use the
sums the simulator accumulated at every sample, and they refuse that result's
decimated ``u`` passed as an array.
"""

from __future__ import annotations

import numpy as np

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
    "chattering_amplitude",
    "sigma_accuracy",
    "harmonic_fit",
    "tracking_metrics",
    "piecewise_metrics",
    "dominant_frequency",
    "chattering_spectrum",
    "law_operations",
    "canonical_operations",
]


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
        Percent, 0 for a response that never passes the target.
    """
    t, y = _prepare(t, y)
    y0 = y[..., 0] if y0 is None else np.asarray(y0, dtype=float)
    direction = np.sign(target - y0)
    past = (y - target) * direction[..., None]
    return (100 * np.maximum(past.max(-1), 0) / np.abs(target - y0))[()]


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


def chattering_amplitude(t, u, window=None, smooth=0.1):
    """Half the 1-99 % peak-to-peak of ``u`` about its moving average.

    This is the "+-0.07" kind of number read off a zoomed control plot
    (Fig. 4.14): the moving average over ``smooth`` seconds removes the
    slow part of the control, and percentiles ignore isolated spikes.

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
    return (0.5 * (hi - lo))[()]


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
    """The standard table for a set-point response of a :class:`SimulationResult`.

    Parameters
    ----------
    result : SimulationResult
        A single run that finished.
    target : float, optional
        The set point; default the reference's final value.
    window : float, optional
        Length of the steady-state window (s) for the steady-state error,
        chattering index and sigma accuracy; default the last 10 %.

    Returns
    -------
    dict
        settling_time, rise_time, overshoot_pct, steady_state_error, iae,
        energy, chattering_index, sigma_accuracy.
    """
    result.single("tracking_metrics")
    if not result.status.ok:
        raise ValueError(f"tracking_metrics: the run was stopped ({result.status})")
    t, y = result.t, result.y
    target = float(result.reference[-1]) if target is None else float(target)
    window = 0.1 * (t[-1] - t[0]) if window is None else float(window)
    return {
        "settling_time": float(settling_time(t, y, target)),
        "rise_time": float(rise_time(t, y, target)),
        "overshoot_pct": float(overshoot(t, y, target)),
        "steady_state_error": float(steady_state_error(t, y, target, window)),
        "iae": float(iae(t, y - result.reference)),
        "energy": float(energy(result)),
        "chattering_index": float(chattering_index(result, window=window)),
        "sigma_accuracy": float(sigma_accuracy(t, result.sigma, window)),
    }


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
        ``settling_time`` (from the step's start), ``overshoot_pct``,
        ``steady_state_error``.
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
                "overshoot_pct": float(overshoot(t, y, level, y0=y0)),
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
    from scipy.signal import welch  # on first use: `import smclab` stays light

    t, u = _prepare(t, u)
    sel = _window(t, window)
    ts, us = t[sel], u[..., sel]
    if ts.size < 16:
        raise ValueError(
            f"dominant_frequency: window = {window!r} s leaves {ts.size} samples; needs at least 16"
        )
    dt = np.diff(ts)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0.0):
        raise ValueError("dominant_frequency: t must be evenly spaced (a fixed-step run)")
    if isinstance(nperseg, bool) or int(nperseg) != nperseg or nperseg < 16:
        raise ValueError(f"dominant_frequency: nperseg = {nperseg!r} must be an integer >= 16")
    f, p = welch(us, fs=1.0 / dt[0], nperseg=min(int(nperseg), ts.size), detrend="linear", axis=-1)
    return f[1:][np.argmax(p[..., 1:], axis=-1)][()]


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
    from scipy.signal import welch

    t, u = _prepare(t, u)
    sel = _window(t, window)
    ts, us = t[sel], u[..., sel]
    if ts.size < 16:
        raise ValueError(
            f"chattering_spectrum: window = {window!r} s leaves {ts.size} samples; "
            "needs at least 16"
        )
    dt = np.diff(ts)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0.0):
        raise ValueError("chattering_spectrum: t must be evenly spaced (a fixed-step run)")
    if isinstance(nperseg, bool) or int(nperseg) != nperseg or nperseg < 16:
        raise ValueError(f"chattering_spectrum: nperseg = {nperseg!r} must be an integer >= 16")
    f, p = welch(us, fs=1.0 / dt[0], nperseg=min(int(nperseg), ts.size), detrend="linear", axis=-1)
    usable = np.flatnonzero((f >= min_frequency) & (f > 0))
    if usable.size == 0:
        raise ValueError(
            f"chattering_spectrum: min_frequency = {min_frequency!r} Hz leaves no frequency "
            f"below the Nyquist frequency {f[-1]:g} Hz"
        )
    p = np.atleast_2d(p)
    peak = usable[np.argmax(p[:, usable], axis=-1)]
    df = f[1] - f[0]
    nyquist = (abs(2 * f[-1] * dt[0] - 1) < 1e-9) & (peak >= f.size - 1 - bins)
    ends = np.where(nyquist, f.size, peak + bins + 1)
    power = np.array([row[max(1, j - bins) : e].sum() * df for row, j, e in zip(p, peak, ends)])
    amplitude = np.sqrt(np.where(nyquist, 1.0, 2.0) * power)
    shape = np.shape(us)[:-1]
    return f[peak].reshape(shape)[()], amplitude.reshape(shape)[()]


class _Counted:
    """A number that counts every arithmetic operation or ufunc call made with it."""

    __array_priority__ = 1000

    def __init__(self, tally):
        self.tally = tally

    def _op(self, *_):
        self.tally[0] += 1
        return _Counted(self.tally)

    __add__ = __radd__ = __sub__ = __rsub__ = __mul__ = __rmul__ = _op
    __truediv__ = __rtruediv__ = __pow__ = __rpow__ = __neg__ = __abs__ = _op

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        self.tally[0] += 1
        return _Counted(self.tally)


def law_operations(law, n):
    """Floating-point operations a law computes per sample, counted by running its kernel.

    The law's kernel (:meth:`smclab.laws.base.Law.kernel`, the arithmetic both
    simulator backends run) is called once with numbers that count what is done with
    them: each ``+ - * /``, power and function (``sign``, ``|.|``, ``sqrt``,
    ``maximum``) on the errors, the canonical form's ``phi`` and ``gamma`` or the
    law's own states is one operation; products of gains alone, computed once, are
    not. Each internal state adds two for its forward-Euler update. The canonical form
    itself, which every law needs first, is :func:`canonical_operations`.

    Parameters
    ----------
    law : Law
        A law with a kernel (FOSMC, STA, ISMC, FTSMC, PolePlacement, ...).
    n : int
        The relative degree (the number of tracking errors), 4 for the ball and beam.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        For a law without a kernel.

    Examples
    --------
    >>> from smclab.laws import FOSMC
    >>> law_operations(FOSMC(c=(80.0, 48.0, 24.0), K=50.0), 4)
    18
    """
    kernel = law.kernel()
    if kernel is None:
        raise ValueError(f"law_operations: {type(law).__name__} has no kernel to count")
    tally = [0]
    states = [_Counted(tally) for _ in law.state_names]
    e = np.array([_Counted(tally) for _ in range(int(n))], dtype=object)
    kernel.control(*kernel.gains, *states, e, *(_Counted(tally) for _ in range(3)))
    return tally[0] + 2 * len(states)


def canonical_operations(model):
    """Floating-point operations of a model's canonical form per sample: ``xi``, ``phi``, ``gamma``.

    Counted by :func:`sympy.count_ops` on the form's expressions after common
    subexpressions are taken out (:func:`sympy.cse`), as a compiled evaluation
    computes them once.

    Parameters
    ----------
    model : Model
        A plant model with a canonical form (``model.normal_form``).

    Returns
    -------
    int
    """
    import sympy as sp

    nf = model.normal_form
    replacements, reduced = sp.cse([*nf.xi_expr, nf.phi_expr, nf.gamma_expr])
    return int(sum(sp.count_ops(rhs) for _, rhs in replacements) + sum(map(sp.count_ops, reduced)))
