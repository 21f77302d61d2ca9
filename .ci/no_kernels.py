"""A pytest plugin (``-p no_kernels``, with ``.ci/`` on ``PYTHONPATH``) that deselects the
tests which start a Jupyter kernel inside modules that otherwise compute numbers: by
fixture (the chapters' ``quick_run``, compare's ``template_runs``) and one test by name
(test_chapter3 calls the report runner itself). The modules that are all kernels (the
report runner's, the README's) ``.ci/run`` leaves out by name with the others that
compute nothing a CPU can change.

Used by ``other-cpu`` (``.ci/run``): on the emulated AVX2 CPU the ``report`` check
executes every notebook in full and compares its outputs with the committed ones, the
stricter check of what those short runs compute.
"""

import pytest

FIXTURES = {"quick_run", "quick_results", "template_runs"}
NAMES = {"test_notebook_writes_the_promised_results"}


def _starts_kernel(item):
    return (bool(FIXTURES & set(getattr(item, "fixturenames", ())))
            or getattr(item, "originalname", None) in NAMES)


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config, items):
    keep = [item for item in items if not _starts_kernel(item)]
    drop = [item for item in items if _starts_kernel(item)]
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep
