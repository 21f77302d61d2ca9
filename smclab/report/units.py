"""Units and meanings of the results the notebooks write, for ``smclab compare``.

A results file may describe its own numbers: ``write_results(path, data,
about={...})`` writes them under the key ``"_about"``, and
:func:`smclab.report.compare.describe` reads that first. This table is the
fallback for the results a notebook does not describe: it names the quantities that mean
the same in every chapter (a settling time is in seconds wherever it is
written), keyed by the last part of a result's path, or a longer tail where the
last part alone is ambiguous. A key that means different things in different
notebooks (``K``, ``eps``, ``error``) is left out: the notebook must say.

Each value is ``(unit, meaning)``; ``""`` for a pure number. The metrics are the
registry's (:data:`smclab.metrics.METRICS`), under their names (the keys
:func:`smclab.metrics.tracking_metrics` returns): their units are written in the signals'
units, ``[y]`` for the output's, ``[u]`` the input's, ``[sigma]`` the sliding variable's
(``[u]^2 s`` for the control energy).
"""

from __future__ import annotations

from ..metric_registry import GENERIC
from ..metrics import METRICS


def _metrics() -> dict[str, tuple[str, str]]:
    """``(unit, meaning)`` of each metric of the registry, by name."""
    return {name: (m.units_for(GENERIC), m.description) for name, m in METRICS.items()}


UNITS: dict[str, tuple[str, str]] = {
    **_metrics(),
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
    "energy_15s": (
        "",
        "control energy over the first 15 s (5.51), the input's unit squared times s",
    ),
    "x1_final": ("m", "ball position at the end of the run"),
    "poles": ("1/s", "closed-loop poles"),
    "accuracy_slope_fosmc": (
        "",
        "log-log slope of FOSMC's sliding accuracy against Ts (1 expected)",
    ),
    "accuracy_slope_sta": ("", "log-log slope of STA's sliding accuracy against Ts (2 expected)"),
    "amplitude_ratio": ("", "ratio of output to reference amplitude"),
    "ranges_pct": ("%", "half-widths of the Monte Carlo draws"),
    "seed": ("", "seed of the random draws"),
}
