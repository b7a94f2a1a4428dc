"""NetCDF input/output of results Datasets (docs/results.md), atomic and chunk-wise.

- :func:`write_dataset` writes with the h5netcdf engine to a temporary file in the target's
  folder, flushes it to disk and renames it over the target (``os.replace``), so a reader
  never sees a half-written ``results.nc``.
- :class:`PartialWriter` lets a long run save its output in chunks while it runs: each chunk
  is an atomically written file ``<stem>.partial/part-000000.nc`` (every sample is encoded
  once, there); :meth:`PartialWriter.finalize` joins them into the target (``status``
  ``completed``, or ``failed`` with a message; with ``chunk``, by copying the compressed
  stored chunks, :mod:`planetflex.results.concat`) and removes the chunk folder. A run killed outright leaves the chunks, which
  :func:`read_partial` and :func:`recover` turn into a Dataset / file with ``status = partial``.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import xarray as xr

from planetflex.atomic import atomic_target
from planetflex.errors import InputError

ENGINE = "h5netcdf"
SAMPLE_DIMS = ("time", "angle")
_PART = "part-{:06d}.nc"


def _attr(value: Any) -> Any:
    """An attribute value NetCDF can store (bool -> int, None -> "", containers -> JSON)."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, str | int | float | np.integer | np.floating):
        return value
    if isinstance(value, list | tuple | np.ndarray):
        arr = np.asarray(value)
        if arr.dtype.kind in "iuf" and arr.ndim == 1:
            return arr
    if isinstance(value, dict | list | tuple):
        return json.dumps(value, default=str)
    return str(value)


def _prepared(ds: xr.Dataset) -> xr.Dataset:
    out = ds.copy(deep=False)
    out.attrs = {str(k): _attr(v) for k, v in ds.attrs.items()}
    for name in list(out.variables):
        var = out[name]
        out[name].attrs = {str(k): _attr(v) for k, v in var.attrs.items()}
        if var.dtype == bool:
            out[name] = var.astype(np.int8)
    return out


def _encoding(ds: xr.Dataset, level: int, chunk: int | None = None
              ) -> dict[str, dict[str, Any]]:
    """zlib at ``level`` (0: none) on the arrays of rank >= 2, floats byte-shuffled first;
    with ``chunk``, those with a sample dimension first are stored in chunks of ``chunk``
    samples (a shorter array in one chunk), which :meth:`PartialWriter.finalize` copies
    without recompressing."""
    out: dict[str, dict[str, Any]] = {}
    if level <= 0:
        return out
    for n, v in ds.data_vars.items():
        if v.dtype.kind not in "iuf" or v.ndim < 2:
            continue
        enc: dict[str, Any] = {"zlib": True, "complevel": int(level)}
        if v.dtype.kind == "f":        # byte planes first: smaller and faster (float64:
            enc["shuffle"] = True      # 2.8 -> 1.9 s, 16.9 -> 14.6 MB per 2048 RM samples)
        if chunk and v.dims[0] in SAMPLE_DIMS and v.shape[0] > 0 and all(v.shape):
            enc["chunksizes"] = (min(int(chunk), v.shape[0]), *v.shape[1:])
        out[str(n)] = enc
    return out


#: the sampled fields always stored in float64 (besides the sample coordinate itself): one
#: float32 ulp of theta_c at 2 pi is 4.8e-7 rad, 0.37 um at the planet radius
FLOAT64_ALWAYS = ("theta_c",)


def with_precision(ds: xr.Dataset, precision: str) -> xr.Dataset:
    """``ds`` with its floating response fields in ``precision`` ("float64" or "float32"):
    every float64 data variable with a sample dimension except :data:`FLOAT64_ALWAYS`."""
    if precision == "float64":
        return ds
    if precision != "float32":
        raise ValueError(f"precision {precision!r}: expected 'float64' or 'float32'")
    out = ds.copy(deep=False)
    for name, var in ds.data_vars.items():
        if (name not in FLOAT64_ALWAYS and var.dtype == np.float64
                and any(d in var.dims for d in SAMPLE_DIMS)):
            out[name] = var.astype(np.float32)
    return out


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str], compress: bool = True,
                  level: int = 1, chunk: int | None = None, precision: str = "float64"
                  ) -> Path:
    """Write ``ds`` to ``path`` atomically (h5netcdf; zlib at ``level`` on arrays of rank
    >= 2 unless ``compress`` is false; ``chunk``: samples per stored chunk, see
    :func:`_encoding`; ``precision``: :func:`with_precision`)."""
    return _write_ready(_prepared(with_precision(ds, precision)), path,
                        level if compress else 0, chunk)


def _write_ready(ready: xr.Dataset, path: str | os.PathLike[str], level: int,
                 chunk: int | None) -> Path:
    p = Path(path)
    with atomic_target(p) as tmp:
        ready.to_netcdf(tmp, engine="h5netcdf", encoding=_encoding(ready, level, chunk))
    return p


def read_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a results file fully into memory (the file is closed on return)."""
    p = Path(path)
    if not p.is_file():
        raise InputError("results", str(p), "file not found")
    try:
        with xr.open_dataset(p, engine=ENGINE) as ds:
            return ds.load()
    except OSError as exc:
        raise InputError("results", str(p), f"not a readable NetCDF file ({exc})") from None


def partial_dir(path: str | os.PathLike[str]) -> Path:
    """The chunk folder of a target: ``DIR/results.nc`` -> ``DIR/results.partial``."""
    p = Path(path)
    return p.with_name(p.stem + ".partial")


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.nc")) if folder.is_dir() else []


def _sample_dim(ds: xr.Dataset) -> str:
    for d in SAMPLE_DIMS:
        if d in ds.dims:
            return d
    raise ValueError(f"a results chunk needs a 'time' or 'angle' dimension, got {tuple(ds.dims)}")


def _join(parts: list[Path]) -> xr.Dataset:
    chunks = [read_dataset(p) for p in parts]
    d = _sample_dim(chunks[0])
    if len(chunks) == 1:
        return chunks[0]
    joined = xr.concat(chunks, dim=d, data_vars="minimal", coords="minimal", compat="override",
                       join="outer", combine_attrs="override")
    joined.attrs = dict(chunks[-1].attrs)
    return joined


def read_partial(path: str | os.PathLike[str]) -> xr.Dataset | None:
    """The chunks an unfinished run saved for ``path``, joined (``status = partial``), or
    ``None`` if there are none."""
    parts = _parts(partial_dir(path))
    if not parts:
        return None
    ds = _join(parts)
    ds.attrs["status"] = "partial"
    return ds


def recover(path: str | os.PathLike[str], message: str = "") -> Path | None:
    """Write the saved chunks of an interrupted run to ``path`` (``status = partial``) and
    remove them; ``None`` if there was nothing to recover."""
    ds = read_partial(path)
    if ds is None:
        return None
    ds.attrs["message"] = message or ds.attrs.get("message", "") or \
        "recovered from the chunks of an interrupted run"
    out = write_dataset(ds, path)
    shutil.rmtree(partial_dir(path), ignore_errors=True)
    return out


def open_lazy(path: str | os.PathLike[str]) -> xr.Dataset:
    """A results file opened lazily (dask arrays: a file larger than memory reads one
    chunk at a time; nothing is read until a value is needed)."""
    return xr.open_dataset(path, engine=ENGINE, chunks={})


@contextmanager
def open_partial(path: str | os.PathLike[str]) -> Iterator[xr.Dataset | None]:
    """The chunk files of ``path``'s run as one lazy Dataset (None if there are none),
    closed at the end of the block."""
    parts = _parts(partial_dir(path))
    if not parts:
        yield None
        return
    with xr.open_dataset(parts[0], engine=ENGINE) as first:
        dim = _sample_dim(first)
    ds = xr.open_mfdataset(parts, engine=ENGINE, combine="nested", concat_dim=dim,
                           data_vars="minimal", coords="minimal", compat="override",
                           join="outer", combine_attrs="override")
    try:
        yield ds
    finally:
        ds.close()


def continue_partial(path: str | os.PathLike[str], samples: int,
                     last_sample: float | None) -> None:
    """Make ``results.partial/`` of ``path`` hold exactly the ``samples`` samples (the last
    at ``last_sample``) that a restart file recorded: chunk files written after it and
    temporary files of a write that a kill cut short are removed; a finished run's
    ``results.nc`` (a run being extended) becomes the first chunk again. An InputError if
    the files on disk do not hold those samples."""
    p = Path(path)
    folder = partial_dir(p)
    if p.is_file():
        if _parts(folder):                  # killed between the join and the clean-up
            p.unlink()
        else:
            folder.mkdir(parents=True, exist_ok=True)
            os.replace(p, folder / _PART.format(0))
    for tmp in list(folder.glob(".*.tmp")) + list(p.parent.glob(f".{p.name}.*.tmp")):
        tmp.unlink(missing_ok=True)
    kept = 0
    for part in _parts(folder):
        with xr.open_dataset(part, engine="h5netcdf") as ds:
            t = ds[_sample_dim(ds)].values
        if last_sample is not None and t.size and float(t[0]) <= float(last_sample):
            kept += int(t.size)
        else:
            part.unlink()
    if kept != samples:
        raise InputError("DIR", str(p.parent), f"{folder.name}/ holds {kept} samples up to "
                         f"the restart file, which recorded {samples}: the files were changed "
                         f"after the run stopped")


class PartialWriter:
    """Chunk-wise, crash-safe writing of one run's results to ``path``.

    ``mode="w"`` starts afresh (stale chunks of an earlier run are removed); ``"a"`` continues
    after the chunks already saved. Each :meth:`append` must start after the last saved
    sample. As a context manager: an exception finalises what was saved with ``status =
    failed`` and the exception's message, then propagates; a normal exit finalises
    ``completed`` unless :meth:`finalize` was called.
    """

    def __init__(self, path: str | os.PathLike[str], mode: str = "w", compress: bool = True,
                 level: int = 1, chunk: int | None = None, precision: str = "float64"
                 ) -> None:
        if mode not in ("w", "a"):
            raise ValueError(f"mode = {mode!r}: must be 'w' or 'a'")
        self.path = Path(path)
        self.folder = partial_dir(self.path)
        self.compress = compress
        self.level = level if compress else 0
        self.chunk = chunk
        self.precision = precision
        self.done = False
        if mode == "w" and self.folder.exists():
            shutil.rmtree(self.folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        parts = _parts(self.folder)
        self._count = len(parts)
        #: what the join needs of each chunk file (kept from append; None after a resume,
        #: when the earlier files are read again instead)
        self._heads: list[Any] | None = [] if not parts else None
        self._last: float | None = None
        self._dim: str | None = None
        if parts:
            last = read_dataset(parts[-1])
            self._dim = _sample_dim(last)
            self._last = float(last[self._dim].values[-1])

    @property
    def chunks(self) -> int:
        """Number of chunks saved so far."""
        return self._count

    @property
    def last_sample(self) -> float | None:
        """Coordinate of the last saved sample (s or rad), ``None`` before the first chunk."""
        return self._last

    def append(self, chunk: xr.Dataset) -> Path:
        """Save one chunk (samples after the last saved one) atomically; returns its file."""
        if self.done:
            raise RuntimeError(f"{self.path}: already finalised")
        d = _sample_dim(chunk)
        if self._dim is not None and d != self._dim:
            raise ValueError(f"chunk has dimension {d!r}, earlier chunks {self._dim!r}")
        c = np.asarray(chunk[d].values, dtype=float)
        if c.size == 0:
            raise ValueError("empty chunk")
        if np.any(np.diff(c) <= 0):
            raise ValueError(f"chunk {d} samples must increase")
        if self._last is not None and not c[0] > self._last:
            raise ValueError(f"chunk starts at {d} = {c[0]!r}, not after the last saved sample "
                             f"{self._last!r}")
        part = chunk.copy(deep=False)
        part.attrs = dict(chunk.attrs)
        part.attrs["status"] = "partial"
        ready = _prepared(with_precision(part, self.precision))
        out = _write_ready(ready, self.folder / _PART.format(self._count), self.level,
                           self.chunk)
        if self._heads is not None and self.chunk and self.level > 0:
            from planetflex.results.concat import head

            self._heads.append(head(ready, d))
        self._count += 1
        self._dim = d
        self._last = float(c[-1])
        return out

    def finalize(self, status: str = "completed", message: str = "",
                 attrs: dict[str, Any] | None = None) -> Path | None:
        """Join the chunks into ``path`` with ``status`` / ``message`` (and ``attrs``), remove
        the chunk folder; ``None`` (and no file) if nothing was saved."""
        if self.done:
            raise RuntimeError(f"{self.path}: already finalised")
        parts = _parts(self.folder)
        self.done = True
        if not parts:
            shutil.rmtree(self.folder, ignore_errors=True)
            return None
        final = {**(attrs or {}), "status": status, "message": message}
        if self.chunk and self.level > 0:    # the parts' stored chunks, copied as they are
            from planetflex.results.concat import concatenate

            heads = self._heads if self._heads and len(self._heads) == len(parts) else None
            out = concatenate(parts, self.path, self._dim or _sample_dim(read_dataset(parts[0])),
                              self.chunk, self.level, final, _prepared, _encoding, heads)
        else:
            ds = _join(parts)
            ds.attrs.update(final)
            out = write_dataset(ds, self.path, self.compress, self.level)
        shutil.rmtree(self.folder, ignore_errors=True)
        return out

    def fail(self, message: str) -> Path | None:
        """Finalise what was saved with ``status = failed`` and ``message``."""
        return self.finalize(status="failed", message=message)

    def __enter__(self) -> PartialWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.done:
            return
        if exc is None:
            self.finalize()
        else:
            self.fail(f"{type(exc).__name__}: {exc}")
