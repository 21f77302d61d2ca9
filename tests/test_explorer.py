"""The live explorer: its widgets drive the compiled simulator, and what it shows is that run."""

import matplotlib
import numpy as np
import pytest

import smclab
from smclab.disturbances import Sinusoid
from smclab.explorer import explore
from smclab.gains import table_5_1

pytest.importorskip("ipywidgets")


@pytest.fixture(autouse=True)
def _agg():
    backend = matplotlib.get_backend()
    matplotlib.use("Agg")
    yield
    matplotlib.use(backend)


def test_the_sliders_are_the_laws_gains_and_the_run_is_simulate_with_them():
    box = explore("FOSMC")
    ex = box.explorer
    row = table_5_1("simulation")["FOSMC"].law_arguments()
    assert [s.description for s in ex.gain_sliders] == ["c1", "c2", "c3", "K"]
    assert [s.value for s in ex.gain_sliders] == pytest.approx([*row["c"], row["K"]])
    ex.gain_sliders[3].value = 2 * row["K"]              # K doubled: the figure is redrawn
    ex.u_max.value = 30.0
    ex.Ts.value = 2e-3
    assert ex.law().K == pytest.approx(2 * row["K"]) and ex.result.Ts == 2e-3
    law = smclab.FOSMC(c=row["c"], K=2 * row["K"], reference=ex.reference)
    x0 = ex.x0.copy()
    x0[0] = ex.r0.value
    direct = smclab.simulate(smclab.BallBeam(), law, x0, ex.t_final, Ts=2e-3, u_max=30.0,
                             disturbance=Sinusoid(ex.d_amplitude.value, 2.0,
                                                  offset=ex.d_offset.value), backend="numba")
    assert ex.result.status == direct.status
    np.testing.assert_array_equal(ex.result.x, direct.x)
    assert np.max(np.abs(ex.result.u)) <= 30.0
    assert "settling time" in ex.metrics.value


def test_a_redraw_prints_nothing_outside_the_widget(capsys):
    """Without a frontend that routes an Output capture (plain Python, a console kernel),
    display() and clear_output() print the figure's repr and terminal escapes: none here."""
    ex = explore("FOSMC").explorer
    ex.gain_sliders[3].value = 2 * ex.gain_sliders[3].value
    out = capsys.readouterr().out
    assert out == "", repr(out)
    before = bytes(ex.figure.value)
    ex.gain_sliders[3].value = 2 * ex.gain_sliders[3].value
    after = bytes(ex.figure.value)
    assert before.startswith(b"\x89PNG") and after.startswith(b"\x89PNG")
    assert after != before                               # the new run was drawn


def test_choosing_another_law_rebuilds_the_sliders():
    ex = explore("FOSMC").explorer
    ex.law_menu.value = "ISMC"
    assert [s.description for s in ex.gain_sliders][-1] == "K"
    assert len(ex.gain_sliders) == 3 + 4 + 1
    assert ex.result.law.name == "ISMC"
    with pytest.raises(ValueError, match="law = 'LQR'"):
        explore("LQR")


def test_a_kernel_without_frontend_gets_a_line_not_widgets(monkeypatch):
    """papermill and nbval execute with allow_stdin=False: no widget, so no widget state."""
    from IPython.core.interactiveshell import InteractiveShell

    import smclab.explorer as explorer

    class Kernel:
        _allow_stdin = False
    shell = InteractiveShell.instance()
    monkeypatch.setattr(shell, "kernel", Kernel(), raising=False)
    try:
        shown = explore("STA")
    finally:
        InteractiveShell.clear_instance()
    assert isinstance(shown, explorer.Placeholder)
    assert repr(shown) == "<smclab explorer (STA): live in JupyterLab only>"


def test_the_sliders_become_a_report_command_that_notebook_05_accepts():
    """The command and YAML name parameters notebook 05 declares, with the sliders' values;
    what 05 cannot say (a surface gain moved) is listed, not dropped silently."""
    import shlex
    from pathlib import Path

    import yaml

    from smclab import report as rp
    from smclab.report.parameters import check_value, parse_cli_value

    ex = explore("STA").explorer
    ex.gain_sliders[3].value = 50.0                      # k1 of (5.21)
    ex.gain_sliders[0].value = 70.0                      # c1: no parameter in 05
    ex.d_offset.value = 0.3
    command, text = ex.report_command()
    words = shlex.split(command)
    assert words[:6] == ["python", "-m", "smclab", "report", "--only", "05"]
    given = {words[i + 1]: parse_cli_value(words[i + 2]) for i in range(6, len(words), 3)}
    assert all(words[i] == "-p" for i in range(6, len(words), 3))
    assert given["sta_k1_override"] == 50 and given["d_offset"] == 0.3
    section = yaml.safe_load(text)["05_comparative_study"]
    assert section == pytest.approx(given) and section["Ts_sim"] == 1e-3
    assert "# no parameter of 05 for: STA c1 = 70" in text
    nb = Path(__file__).resolve().parents[1] / "notebooks" / "05_comparative_study.ipynb"
    declared = rp.notebook_parameters(nb)
    for name, value in given.items():                    # declared there, with its type
        check_value(name, value, declared[name]["inferred_type_name"], nb.name)
