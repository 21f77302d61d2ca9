"""smclab.stable: ensembles a last bit apart, and figures printed only to what they agree on."""

import numpy as np
import pytest

from smclab.stable import APPROX, agreed, agreed_row, bound, median_figures, ulp_ensemble


def test_the_ensemble_steps_one_ulp_at_a_time_around_the_state_itself():
    x0 = np.array([0.28, -1.5, 0.0, 3e-300])
    X = ulp_ensemble(x0, n=5)
    assert X.shape == (4, 5)
    assert np.array_equal(X[:, 2], x0)                                 # the middle run is x0
    up, down = (np.where(x0 != 0, np.nextafter(x0, towards), 0.0) for towards in (np.inf, -np.inf))
    assert np.array_equal(X[:, 3], up) and np.array_equal(X[:, 1], down)   # one ulp either way
    assert np.all(X[2] == 0.0)                                         # a zero stays zero


@pytest.mark.parametrize("x0, n, match", [([[0.1, 0.2]], 3, "shape"), ([0.1], 4, "odd"), ([0.1], 0, "odd"),
                                          ([0.1], 3.0, "odd")])
def test_bad_ensembles_name_the_argument(x0, n, match):
    with pytest.raises(ValueError, match=match):
        ulp_ensemble(x0, n)


def test_figures_that_agree_print_plainly_and_others_as_their_median():
    assert agreed([2.2811, 2.2809, 2.28104], "{:.2f}") == "2.28"
    assert agreed([1.91, 1.93, 1.92, 1.95, 1.90], "{:.3g}") == APPROX + "1.92"
    assert agreed([np.inf, np.inf], lambda v: "never" if np.isinf(v) else f"{v:.1f}") == "never"
    assert agreed([5.9, np.inf, np.inf], lambda v: "never" if np.isinf(v) else f"{v:.1f}") == APPROX + "never"
    with pytest.raises(ValueError, match="empty"):
        agreed([], "{:g}")


def test_a_figure_next_to_or_on_a_rounding_boundary_is_marked():
    assert agreed([2.1235, 2.1241, 2.1242], "{:.2f}") == APPROX + "2.12"   # 2.1242 + 3 x spread rounds up
    assert agreed([2.1215, 2.1221, 2.1222], "{:.2f}") == "2.12"            # far enough from 2.125
    assert agreed([0.3, 0.302, 0.303], "{:.2f}") == APPROX + "0.30"        # a spread of 1/3 of the digit
    assert agreed([2.126, 2.126], "{:.2f}") == "2.13"                     # identical, far from 2.125
    assert agreed([2.1250000000000004] * 3, "{:.2f}") == APPROX + "2.13"  # on the boundary itself


def test_round_off_is_printed_as_a_bound():
    assert bound(2.2e-16, 1e-12) == "below 1e-12"
    assert bound(-3e-9, 1e-12) == "-3.0e-09"


def test_a_row_prints_each_column_as_far_as_the_runs_agree():
    runs = [{"t": 2.2811, "c": 4.1e3}, {"t": 2.2809, "c": 4.8e3}, {"t": 2.28104, "c": 4.5e3}]
    columns = (("t", "{:.2f}", 6), ("c", "{:.2g}", 9), ("t", "{:.0f}", 5, 1e3))
    assert agreed_row(runs, columns) == "  2.28  ≈4.5e+03 ≈2281"
    assert agreed_row(runs[0], columns) == "  2.28   4.1e+03  2281"
    assert median_figures([{"s": "ok", "c": 1.0}, {"s": "x", "c": 5.0}, {"s": "ok", "c": 2.0}]) == {"s": "ok", "c": 2.0}
