"""A decimated result carries what it is: its input says every how many samples it was kept."""

from __future__ import annotations

import numpy as np
import pytest

import smclab
from smclab import metrics
from smclab.gains import gain_set


@pytest.fixture(scope="module")
def kept():
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
    x0 = np.array([[0.4, 0.3], [0, 0.05], [0, 0], [0, 0]])
    return smclab.simulate(smclab.BallBeam(), law, x0, 1.0, record_every=10)


def test_views_of_a_decimated_input_are_refused_and_values_computed_from_it_are_not(kept):
    for view in (kept.u, kept.u[1], kept.run(0).u, kept.u[:, 5:]):
        with pytest.raises(ValueError, match="u was recorded every 10 samples"):
            metrics.energy(kept.t[-view.shape[-1]:], view)
    copy = np.array(kept.u, copy=True)                 # the user's own array: plain numbers
    assert type(copy) is np.ndarray
    assert metrics.energy(kept.t, copy).shape == (2,)
    assert type(kept.u * 1.0) is np.ndarray and type(np.max(kept.u)) is np.float64
    assert repr(kept.u[0, :2]) == repr(np.asarray(kept.u)[0, :2].view(np.ndarray))


def test_the_result_not_a_registry_holds_the_sums(kept):
    from smclab.simulation import result
    assert not [name for name, v in vars(result).items() if isinstance(v, dict)
                and not name.startswith("__")]
    assert kept.u_energy.shape == kept.u.shape and kept.u_variation.shape == kept.u.shape
    np.testing.assert_array_equal(metrics.energy(kept), kept.u_energy[:, -1])
