"""Where generated modules and numba's compiled code are kept between sessions.

A generated module is written as ``<cache>/kernels/smclab_<hash>.py``, where the
hash covers its whole source and the numba version, and imported from there;
its functions are ``@njit(cache=True)``, so numba keeps their machine code
beside it (in ``__pycache__``) and a second interpreter loads it instead of
compiling. ``<cache>`` is ``$SMCLAB_CACHE`` if set, else ``~/.cache/smclab``.
Like ``NUMBA_CACHE_DIR``, which it sets for numba when that is not set
already (before numba is imported), it is only read once per process.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

__all__ = ["cache_dir", "load_module", "numba"]

_MODULES = {}  # source hash -> imported module, for this process


def cache_dir() -> Path:
    """The cache folder: ``$SMCLAB_CACHE``, else ``~/.cache/smclab``.

    Returns
    -------
    pathlib.Path
    """
    env = os.environ.get("SMCLAB_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "smclab"


def numba():
    """numba, imported on first use with its cache inside :func:`cache_dir` unless
    ``NUMBA_CACHE_DIR`` says otherwise.

    Returns
    -------
    module
        The numba package.
    """
    if "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir() / "numba"))
    try:
        import numba as nb
    except ImportError:  # pragma: no cover - numba is a pinned dependency
        raise ImportError("simulate(backend='numba') needs numba: pip install numba") from None
    return nb


def load_module(source: str):
    """The module of generated `source`, written to the cache on first use and imported.

    The file name is a hash of the source and numba's version, so a change of
    either gives a new module (and numba compiles again); the same source in a
    new interpreter finds its file and numba's cached machine code.

    Parameters
    ----------
    source : str
        The generated module's text.

    Returns
    -------
    module
    """
    nb = numba()
    digest = hashlib.sha256(f"{nb.__version__}\n{source}".encode()).hexdigest()[:20]
    if digest in _MODULES:
        return _MODULES[digest]
    folder = cache_dir() / "kernels"
    folder.mkdir(parents=True, exist_ok=True)
    name = f"smclab_{digest}"
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)  # atomic: another process never sees half a file
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba finds a function's module by name
    spec.loader.exec_module(module)
    _MODULES[digest] = module
    return module
