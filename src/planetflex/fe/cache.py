"""Disk cache of condensed components (DESIGN.md 4, ARCHITECTURE.md "Caches").

Key: SHA-256 of a canonical JSON of everything the result depends on (geometry, mesh sizes,
material, master positions, cut-off, STEP file content hash, package and library versions,
the cache format, a hash of the FE source code). Entry: ``<key>.npz`` (numpy arrays only, read with ``allow_pickle=False``:
it cannot execute code) plus ``<key>.json`` (metadata), each written to a temporary file in
the same directory and moved into place with ``os.replace`` (atomic); the JSON is written
last, so an entry without it is incomplete and ignored.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from planetflex.atomic import write_atomic, write_bytes_atomic

FORMAT = 2  # bump when the condensation method changes (invalidates old entries)


def default_dir(cache_dir: str | None) -> Path:
    """The cache directory: the configured one, $PLANETFLEX_CACHE, or ~/.cache/planetflex."""
    if cache_dir:
        return Path(cache_dir).expanduser()
    env = os.environ.get("PLANETFLEX_CACHE")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "planetflex"


def versions() -> dict[str, str]:
    """Versions of planetflex and of the libraries that shape the result."""
    import gmsh
    import scipy
    import skfem

    import planetflex

    return {"planetflex": planetflex.__version__, "gmsh": str(gmsh.__version__),
            "scikit-fem": str(skfem.__version__), "scipy": str(scipy.__version__),
            "numpy": str(np.__version__), "format": str(FORMAT), "source": source_hash()}


@functools.cache
def source_hash() -> str:
    """SHA-256 of the FE package's source files (and the shared component base): any
    change of the code that meshes, assembles or condenses a part invalidates its entries."""
    here = Path(__file__).resolve().parent
    files = sorted(here.glob("*.py")) + [here.parent / "components" / "base.py"]
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def file_hash(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cache_key(payload: Mapping[str, Any]) -> str:
    """SHA-256 of the canonical JSON of ``payload`` plus :func:`versions`."""
    doc = {"payload": payload, "versions": versions()}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), default=_jsonable)
    return hashlib.sha256(text.encode()).hexdigest()


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON-serializable: {type(x).__name__}")


def store(directory: Path, key: str, arrays: Mapping[str, np.ndarray],
          meta: Mapping[str, Any]) -> Path:
    """Write one entry atomically; return the .npz path."""
    directory.mkdir(parents=True, exist_ok=True)
    npz = directory / f"{key}.npz"
    js = directory / f"{key}.json"
    data = {k: np.asarray(v) for k, v in arrays.items()}
    write_atomic(npz, lambda f: np.savez(f, **data))  # type: ignore[arg-type]
    text = json.dumps(dict(meta), sort_keys=True, indent=1, default=_jsonable).encode()
    write_bytes_atomic(js, text)
    return npz


def load(directory: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """The entry's arrays and metadata, or None when absent, incomplete or unreadable."""
    npz = directory / f"{key}.npz"
    js = directory / f"{key}.json"
    if not (npz.is_file() and js.is_file()):
        return None
    try:
        meta = json.loads(js.read_text())
        with np.load(npz, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, KeyError):
        return None
    return arrays, meta
