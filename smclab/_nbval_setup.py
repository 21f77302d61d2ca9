"""pytest plugin for nbval over notebooks/: kernel environment, sanitize file, font cache.

pyproject.toml loads it with ``-p smclab._nbval_setup`` in ``addopts``, so that
``python -m pytest`` and ``python -m pytest notebooks/NAME.ipynb`` (from any
folder) both get it; a conftest.py in tests/ would not reach the notebooks, and
one at the top of the repository would add a file beside the suite's folders.
tests/conftest.py holds what the unit tests share. Only the test extra needs it
(it imports pytest); nothing else in smclab imports it.

* Kernels show their figures inline, whatever MPLBACKEND the caller exported
  (with ``MPLBACKEND=Agg`` a kernel's ``plt.show()`` displays nothing, and every
  plotting cell fails with "Missing output fields"). nbval starts a notebook's
  kernel while setting up its first cell, with a copy of this process'
  environment; the kernels of ``smclab report`` and ``smclab refresh`` get the
  same variables (:data:`smclab.report.KERNEL_ENV`). The hook below sets them
  only while a notebook's cell is set up, so pytest's own process keeps its
  environment.
* Those figures are shown as text and not drawn
  (:func:`smclab.report.kernels.text_figures_env`): nbval compares a figure's
  text, ``<Figure size ... with N Axes>``, and skips its PNG, so drawing it would
  only cost time (about a third of a plotting notebook's). ``smclab report``
  draws every figure and fails a notebook that loses one.
* The sanitize file named in pyproject.toml is found from the repository's root
  when pytest runs elsewhere.
* matplotlib's font cache is built before any kernel starts: on a fresh machine
  its one-time notice on stderr would count as an nbval mismatch.
"""

from pathlib import Path

import pytest

from smclab.report import KERNEL_ENV
from smclab.report.kernels import text_figures_env


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    if item.path.suffix != ".ipynb":
        return (yield)
    with pytest.MonkeyPatch.context() as env:
        for name, value in {**KERNEL_ENV, **text_figures_env()}.items():
            env.setenv(name, value)
        return (yield)


def pytest_configure(config):
    option = getattr(config.option, "nbval_sanitize_with", None)
    if option and not Path(option).is_file() and (config.rootpath / option).is_file():
        config.option.nbval_sanitize_with = str(config.rootpath / option)


def pytest_sessionstart(session):
    import matplotlib.font_manager  # noqa: F401
