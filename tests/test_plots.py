"""The shared figure helpers: one colour per law, the overlay + grid pattern."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import smclab  # noqa: E402
from smclab.gains import gain_set  # noqa: E402
from smclab.plots import LAW_COLORS, law_color, plot_comparison  # noqa: E402

X0 = [0.3, 0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def runs():
    plant = smclab.BallBeam()
    laws = {"FOSMC": gain_set("5.1", "FOSMC", "simulation"),
            "STA": gain_set("5.1", "STA", "simulation"),
            "ISMC": gain_set("5.1", "ISMC", "simulation").reversed("k")}
    out = {name: smclab.simulate(plant, gs.make_law(reference=0.22), X0, 0.5)
           for name, gs in laws.items()}
    out["mystery"] = out["FOSMC"]
    return out


def test_law_color_takes_the_longest_matching_name():
    assert law_color("SSTA mu=3") == LAW_COLORS["SSTA"] != LAW_COLORS["STA"]
    assert law_color("STA") == LAW_COLORS["STA"]
    assert law_color("ISMC (ours)") == LAW_COLORS["ISMC"]
    assert law_color("bang-bang") is None
    assert len(set(LAW_COLORS.values())) == len(LAW_COLORS)


def test_plot_comparison_draws_each_law_once_per_panel_in_its_colour(runs):
    fig = plot_comparison(runs, "y", zoom=(0.3, 0.5), styles={"mystery": {"ls": ":"}})
    overlay, zoom, *panels = fig.axes
    assert [a.get_title() for a in panels] == list(runs)
    names = [line.get_label() for line in overlay.get_lines()]
    assert names == [*runs, "$r_d$"]
    for line in overlay.get_lines()[:3]:
        assert mcolors.same_color(line.get_color(), LAW_COLORS[line.get_label()])
    assert overlay.get_lines()[3].get_linestyle() == ":"
    for axis, (label, res) in zip(panels, runs.items()):
        law_lines = [ln for ln in axis.get_lines() if ln.get_label() == label]
        assert len(law_lines) == 1
        np.testing.assert_array_equal(law_lines[0].get_ydata(), res.y)
    # the zoom holds only its window
    t = zoom.get_lines()[0].get_xdata()
    assert t.min() >= 0.3 and t.max() <= 0.5
    # the separate panels share both axes with the first one
    for axis in panels[1:]:
        assert axis.get_shared_x_axes().joined(axis, panels[0])
        assert axis.get_shared_y_axes().joined(axis, panels[0])
    assert not overlay.get_shared_y_axes().joined(overlay, panels[0])
    plt.close(fig)


def test_plot_comparison_shared_range_cuts_off_no_law(runs):
    """The first panel's law moves least (ISMC's slow reading): the shared range must still
    hold FOSMC's whole curve."""
    pair = {"ISMC": runs["ISMC"], "FOSMC": runs["FOSMC"]}
    assert np.ptp(pair["ISMC"].y) < 0.5 * np.ptp(pair["FOSMC"].y)
    fig = plot_comparison(pair, "y", reference=False)
    for axis in fig.axes[1:]:
        lo, hi = axis.get_ylim()
        for res in pair.values():
            assert lo <= res.y.min() and res.y.max() <= hi
    plt.close(fig)


def test_plot_comparison_refuses_batches_and_empty_input(runs):
    batch = smclab.simulate(smclab.BallBeam(), gain_set("5.1", "FOSMC", "simulation").make_law(
        reference=0.22), np.tile(np.array(X0)[:, None], 2), 0.01)
    with pytest.raises(ValueError, match=r"plot_comparison: 'b' is a batch of 2 runs; pass "
                                         r"one run, res.run\(i\)"):
        plot_comparison({"a": runs["FOSMC"], "b": batch})
    with pytest.raises(ValueError, match="results is empty"):
        plot_comparison({})
