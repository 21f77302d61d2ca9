"""The functions that draw or measure one run refuse a batch, all with the same words."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

import smclab
from smclab import animation, metrics, plots
from smclab.gains import gain_set

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def batch():
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
    return smclab.simulate(smclab.BallBeam(), law, np.tile([[0.4], [0], [0], [0]], 3), 0.1)


@pytest.mark.parametrize("owner, call", [
    ("plot_response", lambda b: plots.plot_response({"b": b})),
    ("plot_comparison", lambda b: plots.plot_comparison({"b": b})),
    ("tracking_metrics", lambda b: metrics.tracking_metrics(b)),
    ("piecewise_metrics", lambda b: metrics.piecewise_metrics(b, [0.0, 0.05], [0.2, 0.3])),
    ("animation", lambda b: animation.ball_beam_frames(b, [0.0])),
    ("pendulum_frames", lambda b: animation.pendulum_frames(b, [0.0])),
])
def test_a_batch_is_refused_with_how_to_pick_one_run(batch, owner, call):
    with pytest.raises(ValueError, match=rf"^{owner}: .* is a batch of 3 runs; pass one run, "
                                         r"res\.run\(i\)$"):
        call(batch)
    one = batch.run(1)
    assert one.single(owner) is one
