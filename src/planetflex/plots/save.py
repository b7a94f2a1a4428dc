"""Atomic figure files: every plot planetflex writes goes through :func:`save_figure`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from planetflex.atomic import atomic_target


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: float | None = None) -> Path:
    """Save a matplotlib figure to ``path`` atomically (PNG unless the suffix names another
    format matplotlib writes, such as .pdf or .svg); missing folders are created."""
    p = Path(path)
    fmt = p.suffix[1:].lower() or "png"
    with atomic_target(p) as tmp:
        if dpi is None:
            fig.savefig(tmp, format=fmt)
        else:
            fig.savefig(tmp, format=fmt, dpi=dpi)
    return p
