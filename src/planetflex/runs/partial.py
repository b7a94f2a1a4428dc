"""The samples of a running run written as it goes (``results.partial/``, issue 11)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import xarray as xr

from planetflex.runs.analysis import join_samples

#: chunks of samples kept waiting for ``save_every`` at most (then written at once)
MAX_PENDING = 4


class PartialSave:
    """Collects the sample chunks of a run: without an output folder in memory
    (:attr:`chunks`, joined into the result at the end); with one, streamed into the chunk
    files of ``results.partial/`` at most every ``every`` seconds (a kill leaves whole files
    for ``planetflex resume`` and ``recover``) and never kept: memory does not grow with the
    run; ``results.nc`` is joined from them by :meth:`finalize` without encoding any sample
    again (:mod:`planetflex.results.concat`). ``resume``: the metadata of the restart file a
    run continues from (the chunk files after it are removed, a finished run's results.nc
    becomes the first chunk again)."""

    def __init__(self, out_dir: Path | None, every: float, *, level: int, chunk: int,
                 precision: str, resume: dict[str, Any] | None = None) -> None:
        self.chunks: list[xr.Dataset] = []
        self.every = every
        self._pending: list[xr.Dataset] = []
        self._last = time.perf_counter()
        self.writer: Any = None
        self.samples = 0
        if out_dir is not None:
            from planetflex.results.io import PartialWriter, continue_partial

            target = Path(out_dir) / "results.nc"
            if resume is not None:
                continue_partial(target, int(resume["samples"]), resume["last_sample"])
                self.samples = int(resume["samples"])
            self.writer = PartialWriter(target, mode="a" if resume is not None else "w",
                                        level=level, chunk=chunk, precision=precision)

    def add(self, part: xr.Dataset) -> None:
        """One more chunk of samples (written if ``every`` seconds have passed, or if
        :data:`MAX_PENDING` chunks wait: memory stays bounded however fast the run is)."""
        if self.writer is None:
            self.chunks.append(part)
        self._pending.append(part)
        self.save(force=len(self._pending) >= MAX_PENDING)

    def save(self, force: bool = False) -> None:
        """Write the chunks not yet written (``force``: whatever the time since the last)."""
        if self.writer is None or not self._pending:
            return
        if not force and time.perf_counter() - self._last < self.every:
            return
        while self._pending:                  # one file per chunk: no joined copy in memory
            part = self._pending.pop(0)
            self.writer.append(part)
            self.samples += int(part.sizes["time"])
        self._last = time.perf_counter()

    def save_all(self) -> tuple[int, float | None]:
        """Write every pending chunk now; (samples on disk, the last one's time)."""
        self.save(force=True)
        return self.samples, (self.writer.last_sample if self.writer is not None else None)

    def joined(self) -> xr.Dataset:
        """Every chunk kept in memory (no output folder) as one Dataset."""
        return join_samples(self.chunks)

    def finalize(self, status: str, message: str, attrs: dict[str, Any]) -> Path | None:
        """Write what is pending and join ``results.nc`` from the chunk files (None without
        an output folder)."""
        if self.writer is None:
            return None
        self.save(force=True)
        path: Path | None = self.writer.finalize(status, message, attrs=attrs)
        return path
