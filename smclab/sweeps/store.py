"""A sweep's results on disk, chunk by chunk (zarr), so that nothing finished is lost.

The store holds one 1-D array per result over the runs in their computed
order (see :class:`~smclab.sweeps.spec.Layout`), cut into zarr chunks of the
sweep's ``chunk_size`` runs, so that each finished sweep chunk is one zarr
chunk per array, written once. A ``done`` array (one byte per chunk, its own
zarr chunk each) is set after a chunk's results are written: a chunk whose
marker is missing (the process was killed while writing it) is computed again.
The sweep's description (:attr:`SweepSpec.description`) is in the group's
attributes; a store written by another specification is refused. The description
holds the definition of each metric the sweep measures (from
:data:`smclab.metrics.METRICS`, or the caller's own), so a store written with other
metrics, or with another definition of one, is refused too, naming them: the store's
arrays are the metrics it was written with.
"""

from __future__ import annotations

import numpy as np

from .chunk import fields

__all__ = ["SweepStore", "StoreMismatch"]


class StoreMismatch(ValueError):
    """The store was written by a sweep with another specification."""


class SweepStore:
    """Open (or create) the store at `path` for `spec`.

    Parameters
    ----------
    path : str or path-like
        A folder, conventionally ending in ``.zarr``.
    spec : SweepSpec

    Raises
    ------
    StoreMismatch
        If the folder holds a sweep of another specification, naming what differs.
    """

    def __init__(self, path, spec):
        import zarr

        self.path = str(path)
        self.spec = spec
        try:
            group = zarr.open_group(self.path, mode="r+")
        except FileNotFoundError:
            group = None
        if group is None or "sweep" not in group.attrs:
            if group is not None and len(list(group.keys())):
                raise StoreMismatch(
                    f"sweep: store={self.path!r} is a zarr group that no sweep "
                    "wrote; choose another path"
                )
            group = self._create(zarr)
        else:
            _check(self.path, group.attrs["sweep"], spec.description)
        self.group = group

    def _create(self, zarr):
        spec = self.spec
        group = zarr.open_group(self.path, mode="w")
        n, c = spec.n_runs, spec.chunk_size
        for name in fields(spec):
            group.create_array(name, shape=(n,), chunks=(c,), dtype="float64", fill_value=np.nan)
        group.create_array("status", shape=(n,), chunks=(c,), dtype="int8", fill_value=-1)
        group.create_array("reason", shape=(n,), chunks=(c,), dtype=str)
        group.create_array(
            "done",
            shape=(spec.n_chunks,),
            chunks=(1,),
            dtype="int8",
            fill_value=0,
            compressors=None,
        )
        group.attrs["sweep"] = spec.description  # last: a store without it is not one yet
        return group

    def done(self) -> np.ndarray:
        """Which chunks are complete (bool, one per chunk)."""
        arr = self.group["done"]
        try:
            return np.asarray(arr[:]) == 1
        except Exception:  # a marker torn by a kill: read them one by one
            out = np.zeros(arr.shape[0], dtype=bool)
            for i in range(arr.shape[0]):
                try:
                    out[i] = arr[i] == 1
                except Exception:
                    pass
            return out

    def write(self, i, result):
        """Write chunk `i`'s results (:func:`~smclab.sweeps.chunk.run_chunk`), then its marker."""
        a, b = self.spec.chunk(i)
        for name, values in result.items():
            self.group[name][a:b] = values
        self.group["done"][i] = 1

    def read(self):
        """Every result over all runs, in computed order: name -> ndarray."""
        out = {name: np.asarray(self.group[name][:]) for name in (*fields(self.spec), "status")}
        out["reason"] = np.asarray(self.group["reason"][:]).astype(object).astype(str)
        return out


def _check(path, stored, wanted):
    """Raise :class:`StoreMismatch` naming the first differences of two descriptions."""
    if stored == wanted:
        return
    diffs = []
    _differences(stored, wanted, "", diffs)
    raise StoreMismatch(
        f"sweep: store={path!r} was written by a different sweep; "
        + "; ".join(diffs[:5])
        + (f" (and {len(diffs) - 5} more)" if len(diffs) > 5 else "")
        + ". Use another store path, or delete this one to start again"
    )


def _differences(a, b, where, out):
    """Append ``"where: store has .., this call .."`` for each differing leaf of `a`, `b`."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in [*a, *(k for k in b if k not in a)]:
            _differences(
                a.get(key, "(absent)"),
                b.get(key, "(absent)"),
                f"{where}[{key!r}]" if where else key,
                out,
            )
    elif a != b:
        out.append(f"{where}: store has {_short(a)}, this call {_short(b)}")


def _short(v, n=120):
    text = repr(v)
    return text if len(text) <= n else text[: n - 3] + "..."
