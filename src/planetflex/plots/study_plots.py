"""Figures of a parameter study (the paper's Figs. 36 and 37) from its summary table.

The summary is the Dataset ``OUT/summary.nc`` of :func:`planetflex.studies.runner.run_study`:
dimension ``case``, coordinates ``group`` and ``status``, one variable per metric
(``rms_ueq_sun``, ``rms_ueq_planet1``, ``rms_ueq_ring_tooth1``, ``rms_ueq_ring_hole1``,
``kgamma_ring_max``, ...). Cases are drawn in panels by group (A, B, C, as in the paper); a
failed case keeps its place on the axis, marked "failed", with no bar.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from planetflex.plots.save import save_figure

_RMS = (("rms_ueq_sun", "sun"), ("rms_ueq_planet1", "planet 1"),
        ("rms_ueq_ring_tooth1", "ring tooth 1"), ("rms_ueq_ring_hole1", "ring hole 1"))
_GROUP_TITLE = {"A": "A: decreasing ring-hole stiffness", "B": "B: ring-hole loosening",
                "C": "C: ring-hole failure"}


def _has(summary: xr.Dataset, var: str) -> bool:
    return var in summary and bool(np.isfinite(np.asarray(summary[var].values, float)).any())


def _groups(summary: xr.Dataset) -> list[tuple[str, list[int]]]:
    cases = [str(c) for c in summary["case"].values]
    groups = ([str(g) for g in summary["group"].values] if "group" in summary.coords
              else [""] * len(cases))
    out: dict[str, list[int]] = {}
    for i, g in enumerate(groups):
        out.setdefault(g, []).append(i)
    return list(out.items())


def _status(summary: xr.Dataset) -> list[str]:
    if "status" in summary.coords or "status" in summary:
        return [str(s) for s in summary["status"].values]
    return ["completed"] * summary.sizes["case"]


def _mark_failed(ax: Axes, x: np.ndarray, idx: list[int], status: list[str]) -> None:
    for xi, i in zip(x, idx, strict=True):
        if status[i] != "completed":
            ax.annotate("failed", (xi, 0.0), xycoords=("data", "axes fraction"),
                        xytext=(0, 4), textcoords="offset points", ha="center", fontsize=7,
                        color="C3", rotation=90)


def _panels(n: int, width_per_case: float, height: float) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(max(6.0, width_per_case), height), layout="constrained")
    axs = fig.subplots(1, n, squeeze=False)[0]
    return fig, list(axs)


def _save(fig: Figure, path: Path, dpi: int) -> Path:
    return save_figure(fig, path, dpi)


def plot_study_rms(summary: xr.Dataset, path: str | Path, dpi: int = 150) -> Path:
    """RMS of u_eq (Eq. 37) of the sun, planet 1, ring tooth 1 and ring hole 1 per case,
    one panel per case group (paper Fig. 36)."""
    groups = _groups(summary)
    status = _status(summary)
    cases = [str(c) for c in summary["case"].values]
    present = [(v, label) for v, label in _RMS if _has(summary, v)]
    if not present:
        raise ValueError("the summary has no rms_ueq_* values")
    fig, axs = _panels(len(groups), 1.2 * len(cases) + 2.0, 4.5)
    width = 0.8 / len(present)
    for ax, (g, idx) in zip(axs, groups, strict=True):
        x = np.arange(len(idx), dtype=float)
        for k, (var, label) in enumerate(present):
            vals = np.array([float(summary[var].values[i]) for i in idx]) * 1e6
            ax.bar(x + (k - (len(present) - 1) / 2) * width, np.nan_to_num(vals, nan=0.0),
                   width=width, color=f"C{k}", label=label)
        ax.set_xticks(x, [cases[i] for i in idx])
        ax.set_title(_GROUP_TITLE.get(g, f"cases {g}".strip()), fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        _mark_failed(ax, x, idx, status)
    axs[0].set_ylabel("RMS of u_eq [um]")
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(present), fontsize=8)
    fig.suptitle("RMS values of vibration displacements per case (Eq. 37; paper Fig. 36)")
    return _save(fig, Path(path), dpi)


def plot_study_load_sharing(summary: xr.Dataset, path: str | Path,
                            var: str = "kgamma_ring_max", dpi: int = 150) -> Path:
    """Maximum ring-planet load-sharing coefficient K_gamma (Eq. 36) per case, one panel per
    case group (paper Fig. 37); where B0 / C0 were not run, A0 (the same configuration) is
    drawn as the group's reference line."""
    if var not in summary:
        raise ValueError(f"the summary has no {var} column")
    groups = _groups(summary)
    status = _status(summary)
    cases = [str(c) for c in summary["case"].values]
    fig, axs = _panels(len(groups), 0.8 * len(cases) + 2.0, 4.0)
    vals_all = np.asarray(summary[var].values, dtype=float)
    finite = vals_all[np.isfinite(vals_all)]
    lo = min(1.0, float(finite.min())) if finite.size else 1.0
    hi = float(finite.max()) if finite.size else 1.1
    pad = 0.1 * max(hi - lo, 1e-3)
    ref = float(vals_all[cases.index("A0")]) if "A0" in cases else None
    ref = ref if ref is not None and math.isfinite(ref) else None
    for ax, (g, idx) in zip(axs, groups, strict=True):
        x = np.arange(len(idx), dtype=float)
        vals = vals_all[idx]
        ax.plot(x, vals, "o-", color="C0", lw=1.0)
        for xi, v in zip(x, vals, strict=True):
            if math.isfinite(v):
                ax.annotate(f"{v:.4f}", (xi, v), xytext=(0, 5), textcoords="offset points",
                            ha="center", fontsize=7)
        ax.axhline(1.0, color="k", lw=0.5)
        if ref is not None and g in ("B", "C") and f"{g}0" not in cases:
            ax.axhline(ref, color="0.4", lw=0.8, ls=":", label=f"A0 = {g}0: {ref:.4f}")
            ax.legend(fontsize=7, loc="lower right")
        ax.set_ylim(lo - pad, hi + 2 * pad)
        ax.set_xticks(x, [cases[i] for i in idx])
        ax.set_xlim(-0.5, len(idx) - 0.5)
        ax.set_title(_GROUP_TITLE.get(g, f"cases {g}".strip()), fontsize=9)
        ax.grid(alpha=0.3)
        _mark_failed(ax, x, idx, status)
    label = "max K_gamma, ring-planet" if var == "kgamma_ring_max" else var
    axs[0].set_ylabel(f"{label} [-]")
    fig.suptitle("Load-sharing coefficient per case (Eq. 36; paper Fig. 37)")
    return _save(fig, Path(path), dpi)


def plot_study(summary: xr.Dataset, outdir: str | Path, dpi: int = 150) -> list[Path]:
    """``study_rms.png`` and ``study_load_sharing.png`` in ``outdir`` (those for which the
    summary holds finite values)."""
    out = Path(outdir)
    paths = []
    if any(_has(summary, v) for v, _ in _RMS):
        paths.append(plot_study_rms(summary, out / "study_rms.png", dpi=dpi))
    if _has(summary, "kgamma_ring_max"):
        paths.append(plot_study_load_sharing(summary, out / "study_load_sharing.png", dpi=dpi))
    return paths
