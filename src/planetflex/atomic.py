"""Atomic file writes: every file planetflex writes (results, caches, input files, figures).

The content goes to a temporary file in the target's folder, is flushed to disk and then
renamed over the target (``os.replace``, atomic on POSIX and Windows): a reader sees either
the old file or the complete new one, never a half-written file, and a failure (or an
interrupt) leaves the old file and no temporary behind. A leaf module: it imports nothing
from planetflex, so every layer may use it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO


def _file_mode() -> int:
    """The mode ``open`` gives a new file: 0o666 less the process umask (read once)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


@contextmanager
def atomic_target(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on a clean exit it is synced and renamed to it.

    For writers that want a file name (``xarray.Dataset.to_netcdf``, ``Figure.savefig``).
    The temporary name ends in ``.tmp``: writers that infer the format from the suffix need
    it given explicitly. Missing parent folders are created.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, _FILE_MODE)          # mkstemp makes 0600; a new file gets 0666 & ~umask
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomic(path: str | os.PathLike[str], write: Callable[[IO[bytes]], object]) -> Path:
    """Call ``write`` on a binary file handle and move the result onto ``path`` atomically."""
    with atomic_target(path) as tmp, open(tmp, "wb") as fh:
        write(fh)
    return Path(path)


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return write_atomic(path, lambda fh: fh.write(data))


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes_atomic(path, text.encode("utf-8"))
