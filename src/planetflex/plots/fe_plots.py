"""Pictures of the flexible ring and carrier: mode shapes (paper Figs. 15, 16) and the carrier
pin deformation under tangential pin forces (Fig. 18). PNG via matplotlib's Agg backend.

The surfaces are drawn as 2D projections of the deformed surface triangles, sorted back to
front (painter's algorithm), coloured by the displacement magnitude; deformations are scaled
so that the largest equals ``exaggeration`` of the part's size. Inputs are the dictionaries of
:func:`planetflex.fe.report.component_modes` and :func:`planetflex.fe.report.pin_deflection`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planetflex.plots.save import save_figure

FloatArray = NDArray[np.float64]


def _axes_view(elev_deg: float, azim_deg: float) -> FloatArray:
    """Rows: screen x, screen y, depth (towards the viewer)."""
    e, a = math.radians(elev_deg), math.radians(azim_deg)
    d = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
    x = np.cross(up, d)
    x /= np.linalg.norm(x)
    y = np.cross(d, x)
    return np.vstack([x, y, d])


def _draw(ax: Any, points: FloatArray, tris: NDArray[np.int64], disp: FloatArray,
          view: FloatArray, exaggeration: float, title: str) -> None:
    from matplotlib import cm
    from matplotlib.collections import PolyCollection

    size = float(np.ptp(points, axis=0).max())
    mag = np.linalg.norm(disp, axis=1)
    scale = exaggeration * size / mag.max() if mag.max() > 0 else 0.0
    p = (points + scale * disp) @ view.T
    tri_xy = p[tris][:, :, :2]
    depth = p[tris][:, :, 2].mean(axis=1)
    order = np.argsort(depth)
    val = mag[tris].mean(axis=1)
    colors = cm.viridis(val / val.max() if val.max() > 0 else val)
    ax.add_collection(PolyCollection(list(tri_xy[order]), facecolors=colors[order],
                                     edgecolors="none", antialiased=False))
    ax.set_xlim(tri_xy[..., 0].min(), tri_xy[..., 0].max())
    ax.set_ylim(tri_xy[..., 1].min(), tri_xy[..., 1].max())
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def write_mode_shapes(report: Mapping[str, Any], out_dir: str | Path, count: int | None = None,
                      exaggeration: float = 0.08, elev_deg: float = 25.0,
                      azim_deg: float = -60.0) -> list[Path]:
    """One PNG per mode (``<component>_mode_NN.png``) of the deformed component."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shapes = report["shapes"]
    pts = np.asarray(shapes["points"])
    tris = np.asarray(shapes["triangles"])
    n = len(shapes["displacements"]) if count is None else min(count,
                                                               len(shapes["displacements"]))
    view = _axes_view(elev_deg, azim_deg)
    name = report.get("component", "part")
    files = []
    for k in range(n):
        fig, ax = plt.subplots(figsize=(5.0, 4.2), dpi=110)
        u = np.asarray(shapes["displacements"][k])
        _draw(ax, pts, tris, u, view, exaggeration,
              f"{name} mode {k + 1}: CMS {report['cms_hz'][k]:.2f} Hz, "
              f"FE {report['fe_hz'][k]:.2f} Hz")
        path = out / f"{name}_mode_{k + 1:02d}.png"
        save_figure(fig, path)
        plt.close(fig)
        files.append(path)
    return files


def write_pin_deflection(result: Mapping[str, Any], path: str | Path,
                         exaggeration: float = 0.05) -> Path:
    """Front view (from +Z) of the carrier under clockwise pin forces, input fixed (Fig. 18)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = np.asarray(result["points"])
    tris = np.asarray(result["triangles"])
    u = np.asarray(result["displacement"])
    fig, ax = plt.subplots(figsize=(5.5, 5.5), dpi=110)
    _draw(ax, pts, tris, u, _axes_view(90.0, 0.0), exaggeration,
          f"carrier: pins under {result['force'] / 1e3:.0f} kN clockwise, input fixed")
    pos = np.asarray(result["pin_positions"])
    pins = np.asarray(result["pins_cms"])
    size = float(np.ptp(pts, axis=0).max())
    mag = float(np.linalg.norm(pins[:, :2], axis=1).max())
    s = 0.12 * size / mag if mag > 0 else 0.0           # arrows: largest = 12 % of the size
    ax.quiver(pos[:, 0], pos[:, 1], s * pins[:, 0], s * pins[:, 1], color="red",
              angles="xy", scale_units="xy", scale=1.0, width=0.006)
    for k, (x, y) in enumerate(pos[:, :2]):
        ax.annotate(f"pin.{k + 1}", (x, y), fontsize=8, color="white", ha="center", va="center")
    ax.annotate("carrier turns counter-clockwise; pins deflect clockwise (red, exaggerated)",
                (0.5, 0.01), xycoords="axes fraction", ha="center", fontsize=7)
    out = save_figure(fig, path)
    plt.close(fig)
    return out
