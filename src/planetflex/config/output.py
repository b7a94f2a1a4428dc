"""Input model of the results output (``[output]``; docs/results.md)."""

from __future__ import annotations

import warnings
from typing import Any, Literal

from pydantic import Field

from planetflex.config.base import Strict, fail

#: keys of ``[solver]`` that moved to ``[output]`` (old name -> new name)
MOVED = {"output_every": "every", "save_every": "save_every"}


class Output(Strict):
    """What a run keeps and how it is written."""

    every: int = Field(10, ge=1, le=1_000_000, description=(
        "keep every n-th time step in the results"))
    save_every: float = Field(30.0, ge=0, le=86400, description=(
        "crash safety: write the samples computed so far to OUT/results.partial/ at most "
        "this often [s of wall time]; 0 writes every chunk of samples"))
    checkpoint_every: float = Field(60.0, ge=0, le=86400, allow_inf_nan=False, description=(
        "restart files: write OUT/checkpoint.npz (the run's whole state) at most this often "
        "[s of wall time], and when SIGTERM or SIGINT stops the run; planetflex resume "
        "continues from it; 0 writes none"))
    precision: Literal["float64", "float32"] = Field("float64", description=(
        "storage of the response fields (displacements, speeds, loads, stiffness); time "
        "and theta_c are always float64 (one float32 ulp at 2 pi is 4.8e-7 rad)"))
    compression: int = Field(1, ge=0, le=9, description=(
        "zlib level of the arrays in results.nc (0: none); floating fields are "
        "byte-shuffled first"))


def move_deprecated(data: Any) -> Any:
    """Move ``solver.output_every`` and ``solver.save_every`` (before [output] existed) to
    ``output.every`` and ``output.save_every``, with a FutureWarning naming the new key;
    both given is an error."""
    if not isinstance(data, dict) or not isinstance(data.get("solver"), dict):
        return data
    solver = dict(data["solver"])
    moved = {old: new for old, new in MOVED.items() if old in solver}
    if not moved:
        return data
    out = dict(data.get("output") or {})
    for old, new in moved.items():
        if new in out:
            raise fail(f"solver.{old}", solver[old], f"deprecated; give output.{new} only")
        out[new] = solver.pop(old)
        warnings.warn(f"solver.{old} is deprecated: use output.{new} ([output] table)",
                      FutureWarning, stacklevel=2)
    return {**data, "solver": solver, "output": out}
