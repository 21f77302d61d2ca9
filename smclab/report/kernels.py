"""The kernels the suite starts: always this environment's Python, always inline figures.

``smclab report`` (through papermill), ``smclab refresh`` (through nbclient)
and nbval (through the pytest plugin :mod:`smclab._nbval_setup`) all give
their kernels :data:`KERNEL_ENV`. Kernels whose figures nobody looks at (nbval's, and
the tests' short report runs) also get :func:`text_figures_env`.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

#: Set in the environment of every kernel the suite starts: ``smclab report``,
#: ``smclab refresh`` and nbval (the pytest plugin smclab/_nbval_setup.py). With ``MPLBACKEND=Agg``
#: exported, as on many headless servers and CI systems, ``plt.show()`` in a
#: kernel would display nothing and the figures would silently be lost; this is
#: the backend ipykernel chooses when MPLBACKEND is unset.
KERNEL_ENV = {"MPLBACKEND": "module://matplotlib_inline.backend_inline"}


#: An IPython kernel configuration under which a shown figure is displayed by its text
#: alone (``<Figure size 640x480 with 1 Axes>``, as beside its PNG) and never drawn; no
#: history database, which kernels running side by side would share.
_TEXT_FIGURES_CONFIG = """\
c.InlineBackend.figure_formats = set()
c.HistoryManager.enabled = False
"""


@functools.cache
def text_figures_env() -> dict[str, str]:
    """Environment for kernels whose figures are shown as text and not drawn.

    nbval compares a figure's output by its text only (its PNG is among the keys it
    skips), and the tests of a notebook's results read its JSON: for them, drawing and
    encoding every figure is most of a plotting cell's time. ``smclab report`` and
    ``smclab refresh`` draw every figure (the book shows them, and a report run fails
    a notebook that loses one).

    Returns
    -------
    dict of str -> str
        ``IPYTHONDIR``: a folder, made once per process, whose kernel configuration
        gives ``InlineBackend.figure_formats`` no format.
    """
    folder = Path(tempfile.mkdtemp(prefix="smclab-ipython-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    (folder / "profile_default").mkdir()
    (folder / "profile_default" / "ipython_kernel_config.py").write_text(_TEXT_FIGURES_CONFIG)
    return {"IPYTHONDIR": str(folder)}


@functools.cache
def kernel_manager_class(figures: bool = True):
    """A jupyter_client kernel manager for the suite's kernels.

    It starts ``python3`` with ``sys.executable``: a ``python3`` kernelspec
    found first on the Jupyter path (say in ``~/.local/share/jupyter``) may
    point at another interpreter, where smclab or the pinned versions are
    missing; nbval's ``--nbval-current-env`` does the same for the tests. And
    every kernel it starts has :data:`KERNEL_ENV` in its environment.

    Parameters
    ----------
    figures : bool, default True
        False: the kernels also get :func:`text_figures_env` (figures shown as text,
        never drawn).
    """
    import zmq
    from ipykernel.kernelspec import RESOURCES, get_kernel_dict
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME, KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager
    from traitlets import default

    class CurrentEnvKernelSpecManager(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            if kernel_name == NATIVE_KERNEL_NAME:
                spec = self.kernel_spec_class(resource_dir=RESOURCES, **get_kernel_dict())
            else:
                spec = super().get_kernel_spec(kernel_name)
            # jupyter_client lays a kernelspec's env over os.environ when it launches
            spec.env = {**spec.env, **KERNEL_ENV, **({} if figures else text_figures_env())}
            return spec

    class CurrentEnvKernelManager(AsyncKernelManager):
        @default("kernel_spec_manager")
        def _kernel_spec_manager_default(self):
            return CurrentEnvKernelSpecManager(data_dir=self.data_dir)

        # Encrypt the local kernel's sockets when pyzmq can; without keys
        # ipykernel 7.4 prints a plain-TCP warning for every notebook.
        @default("transport_encryption")
        def _transport_encryption_default(self):
            return "auto" if zmq.has("curve") else "disabled"

        # jupyter_client interrupts a kernel before every shutdown, in case it is still
        # busy. Ours are shut down after their last cell; a SIGINT that lands while
        # ipykernel handles a late message makes it print "[IPKernelApp] ERROR |
        # KeyboardInterrupt caught in kernel." on the user's terminal (seen in a book
        # run). `interrupt_kernel`, which a cell's timeout uses, still interrupts.
        async def _async_interrupt_kernel(self):
            if self.shutting_down:
                return
            await super()._async_interrupt_kernel()

    return CurrentEnvKernelManager


def warm_matplotlib() -> None:
    """Build matplotlib's font cache here, not inside a notebook.

    On a fresh machine the first import prints "Matplotlib is building the
    font cache" to stderr, which would land in the first notebook's outputs.
    """
    import matplotlib.font_manager  # noqa: F401
