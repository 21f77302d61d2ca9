"""Units and meanings of the results the notebooks write, for ``smclab compare``.

A results file may describe its own numbers: ``write_results(path, data,
about={...})`` writes them under the key ``"_about"``, and
:func:`smclab.report.compare.describe` reads that first. This table is the
fallback for notebooks that do not (yet) say: it names the quantities that mean
the same in every chapter (a settling time is in seconds wherever it is
written), keyed by the last part of a result's path, or a longer tail where the
last part alone is ambiguous. A key that means different things in different
notebooks (``K``, ``eps``, ``error``) is left out: the notebook must say.

Each value is ``(unit, meaning)``; ``""`` for a pure number.
"""

from __future__ import annotations

UNITS: dict[str, tuple[str, str]] = {
    # smclab.metrics, as tracking_metrics and piecewise_metrics name them
    "settling_time": ("s", "time after which the output stays within the settling band"),
    "rise_time": ("s", "time from 10 % to 90 % of the step"),
    "overshoot": ("%", "largest excursion past the target, in percent of the step"),
    "overshoot_pct": ("%", "largest excursion past the target, in percent of the step"),
    "steady_state_error": ("", "mean |target - output| over the steady-state window, in the output's unit"),
    "iae": ("", "integral of |e| dt, the output's unit times s"),
    "ise": ("", "integral of e^2 dt, the output's unit squared times s"),
    "energy": ("", "control energy, the integral of u^2 dt (5.51), the input's unit squared times s"),
    "chattering_index": ("", "total variation of u per second, the input's unit per s"),
    "chattering_amplitude": ("", "peak-to-peak of u's fast part (1st to 99th percentile), the input's unit"),
    "chattering_frequency": ("Hz", "dominant frequency of the input's fast part"),
    "peak_to_peak_mm": ("mm", "peak-to-peak of the ball's position in the steady-state window"),
    "phase_deg": ("deg", "phase of the fitted harmonic"),
    "reaching_time": ("s", "time for sigma to reach its band"),
    "reaching_time_bound": ("s", "bound on the reaching time"),
    "reaching_time_closed_form": ("s", "reaching time of the closed-form solution"),
    "t_reach": ("s", "time to reach the target set"),
    "t_reach_bound": ("s", "bound on the time to reach the target set"),
    "time_to_eps": ("s", "time to enter the eps-neighbourhood of the origin"),
    "time_to_eps_closed_form": ("s", "the same time from the closed form"),
    "linear_time_to_eps": ("s", "time to the eps-neighbourhood on the linear surface"),
    "linear_time_to_eps_closed_form": ("s", "the same time from the closed form"),
    "t_final": ("s", "horizon of the runs"),
    "Ts": ("s", "controller sample period"),
    "Ts_sim": ("s", "controller sample period of the simulations"),
    "Ts_twin": ("s", "controller sample period of the digital twin"),
    "energy_15s": ("", "control energy over the first 15 s (5.51), the input's unit squared times s"),
    "x1_final": ("m", "ball position at the end of the run"),
    "poles": ("1/s", "closed-loop poles"),
    "accuracy_slope_fosmc": ("", "log-log slope of FOSMC's sliding accuracy against Ts (1 expected)"),
    "accuracy_slope_sta": ("", "log-log slope of STA's sliding accuracy against Ts (2 expected)"),
    "amplitude_ratio": ("", "ratio of output to reference amplitude"),
    "ranges_pct": ("%", "half-widths of the Monte Carlo draws"),
    "seed": ("", "seed of the random draws"),
}
