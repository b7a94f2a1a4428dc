"""Joining a run's chunk files into one results file without encoding any sample again.

A long run writes its samples once, as they come, into chunk files
(:class:`planetflex.results.io.PartialWriter`, ``results.partial/part-*.nc``): each is a
complete NetCDF file, written atomically (a kill leaves whole files), whose arrays of rank
>= 2 are compressed in stored chunks of a fixed number of samples. :func:`concatenate` makes
the final ``results.nc`` from them: the file's structure and its small 1-D variables are
written by xarray (the large arrays as zeros, which compress to almost nothing), then every
stored chunk of every large array is copied byte for byte from its chunk file
(``read_direct_chunk`` / ``write_direct_chunk``: no decompression, no recompression); only a
short last chunk is written as data. The result is the same file a single write of the
joined Dataset gives, up to the placement of chunks on disk.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dask.array as da
import h5py
import numpy as np
import xarray as xr

from planetflex.atomic import atomic_target

ENGINE = "h5netcdf"


def _big(var: xr.DataArray, dim: str) -> bool:
    """A variable stored in sample chunks (the rank >= 2 arrays with the sample dim first)."""
    return var.ndim >= 2 and var.dims[0] == dim and var.dtype.kind in "iuf"


@dataclass(frozen=True)
class Head:
    """What :func:`concatenate` needs of one chunk file besides its stored chunks: its
    sample count, its small variables and coordinates (in memory, as written) and the
    large arrays' dims, dtype and attributes (zero samples)."""

    size: int
    small: xr.Dataset
    big: dict[str, xr.Variable]


def head(ds: xr.Dataset, dim: str) -> Head:
    """The :class:`Head` of a chunk Dataset ``ds`` (as written: prepared and in its
    storage precision)."""
    big = [str(n) for n, v in ds.data_vars.items() if _big(v, dim)]
    # the large arrays' zero-sample stand-ins own their (empty) data: a view [:0] would keep
    # the chunk's whole array alive, and memory would grow with the run (issue 15)
    # and the small ones are copied (a 1-D variable can be a column view of the chunk's
    # output rows); the attributes (the input file among them) are the last part's only
    small = ds.drop_vars(big).copy(deep=True).load()
    small.attrs = {}
    return Head(size=int(ds.sizes[dim]), small=small,
                big={n: xr.Variable(ds[n].dims, np.empty((0, *ds[n].shape[1:]),
                                                         ds[n].dtype),
                                    ds[n].attrs, ds[n].encoding) for n in big})


def _read_heads(parts: list[Path], dim: str) -> list[Head]:
    out = []
    for p in parts:
        with xr.open_dataset(p, engine=ENGINE) as h:
            out.append(head(h, dim))
    return out


def concatenate(parts: list[Path], path: str | os.PathLike[str], dim: str, chunk: int,
                level: int, attrs: dict[str, Any], prepared: Any, encoding: Any,
                heads: list[Head] | None = None) -> Path:
    """Write ``path`` from the chunk files ``parts`` (module docstring); ``attrs`` replace
    the last part's attributes; ``prepared`` and ``encoding`` are the writer's own
    (:func:`planetflex.results.io._prepared`, ``_encoding``), so the final file is encoded
    exactly as the parts were. ``heads``: the parts' :class:`Head` (the writer keeps them;
    default: read from the files)."""
    heads = heads if heads is not None else _read_heads(parts, dim)
    if len(heads) != len(parts):
        raise ValueError(f"{len(heads)} heads for {len(parts)} chunk files")
    first = heads[0]
    sizes = [h.size for h in heads]
    total = int(sum(sizes))
    smalls = [h.small for h in heads]
    joined = smalls[0] if len(smalls) == 1 else xr.concat(
        smalls, dim=dim, data_vars="minimal", coords="minimal", compat="override",
        join="outer", combine_attrs="override")
    data: dict[str, Any] = {str(n): joined[n].variable for n in joined.data_vars}
    for n, v in first.big.items():       # zeros chunk by chunk (dask): the placeholders of
        shape = (total, *v.shape[1:])     # a long run would not fit in memory at once
        data[n] = xr.Variable(v.dims, da.zeros(shape, dtype=v.dtype,
                                               chunks=(max(1, min(chunk, total)), *shape[1:])),
                              attrs=dict(v.attrs))
    coords = {str(c): joined[c].variable for c in joined.coords}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs = dict(smalls[-1].attrs)
    if not ds.attrs:                     # heads kept by the writer hold no attributes
        with xr.open_dataset(parts[-1], engine=ENGINE) as last:
            ds.attrs = dict(last.attrs)
    ds.attrs.update(attrs)
    ready = prepared(ds)
    out = Path(path)
    with atomic_target(out) as tmp:
        ready.to_netcdf(tmp, engine=ENGINE, encoding=encoding(ready, level, chunk))
        _copy_chunks(parts, tmp, list(first.big), sizes, chunk)
    return out


def _copy_chunks(parts: list[Path], target: str | os.PathLike[str], names: list[str],
                 sizes: list[int], chunk: int) -> None:
    """Copy the stored chunks of ``names`` from ``parts`` into ``target`` (already laid
    out with the same chunking and filters)."""
    with h5py.File(target, "r+") as dst:
        offset = 0
        for part, size in zip(parts, sizes, strict=True):
            with h5py.File(part, "r") as src:
                for n in names:
                    s, d = src[n], dst[n]
                    if (s.chunks is None or s.chunks[0] != chunk or d.chunks != s.chunks
                            or offset % chunk):
                        d[offset:offset + size] = s[...]      # a short (or unchunked) part
                        continue
                    zero = (0,) * (s.ndim - 1)
                    for i in range(s.id.get_num_chunks()):
                        where = s.id.get_chunk_info(i).chunk_offset
                        mask, raw = s.id.read_direct_chunk(where)
                        d.id.write_direct_chunk((offset + where[0], *zero), raw, mask)
            offset += size
