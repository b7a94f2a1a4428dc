"""Figs. 29-35: the torque dip (1 -> 0.25 -> 1 T0) and drop (1 -> 0.01 T0), RFCDM against RM.

The paper (section 4.3.2): "the abrupt decrease in the input torque reduces the vibration
displacement amplitudes of each component as well as the tooth loads in gear meshes. Those
changes are more remarkably reflected in RFCDM than in RM" (Figs. 29-33); "when the input
torque drops from 1 x T0 to 0.01 x T0, the transient tooth loads in the ring-planet meshes
are below zero at some time, which indicates the meshing tooth is in the loss of contact.
Besides, those tooth loads vary most significantly in RFCDM than in RM and SD" (Fig. 34);
"the abrupt decrease in the input torque will sharply enlarge the load-sharing coefficient
of the ring-planet meshes" (Fig. 35).

Measured on one run per model and profile, with the breakpoints of the profile (the named
``dip`` and ``drop`` of system/loads.py): the windows are rated (before the fall), onset
(from the fall to ``s`` after its end), plateau (the rest of the low level), recovery (from
the rise to ``s`` after it), with ``s`` = min(0.1 s, a third of the low level). Displacements
are the mean u_eq (Eq. 37, the static deflection included, as the paper's figures show it) of
the sun, planet 1, ring tooth 1 and ring hole 1; tooth loads those of planet 1.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from planetflex.results import metrics
from planetflex.validation.rows import Row, Start, Verdict

#: two changes (or K_gamma excesses) are ordered only beyond this relative difference
RESOLUTION = 0.02
#: the sun's u_eq counts as its axial float above this axial share (both models)
AXIAL = 0.99
PARTS: tuple[tuple[str, str, dict[str, int], str], ...] = (
    ("the sun", "sun_displacement", {}, "Fig. 29"),
    ("planet 1", "planet_displacement", {"planet": 0}, "Fig. 30"),
    ("ring tooth 1", "ring_tooth_displacement", {"ring_tooth": 0}, "Fig. 31"),
    ("ring hole 1", "ring_hole_displacement", {"hole": 0}, "Fig. 32"))


def dip_windows(times: Sequence[float]) -> dict[str, tuple[float, float]]:
    """rated / onset / plateau / recovery windows of a dip with breakpoints
    (0, fall start, fall end, rise start, rise end)."""
    _, a, b, c, d = (float(t) for t in times[:5])
    s = min(0.1, (c - b) / 3.0)
    return {"rated": (0.0, a), "onset": (a, b + s), "plateau": (b + s, c),
            "recovery": (c, d + s)}


def _ueq(ds: xr.Dataset, var: str, sel: dict[str, int], w: tuple[float, float]) -> float:
    return float(metrics.u_eq(metrics.select_window(ds, w)[var]).isel(sel).mean())


def _axial_share(ds: xr.Dataset, w: tuple[float, float]) -> float:
    d = metrics.select_window(ds, w)["sun_displacement"]
    return float(np.abs(d.isel(axis=2)).mean() / metrics.u_eq(d).mean())


def displacement_rows(rf: xr.Dataset, rm: xr.Dataset, times: Sequence[float],
                      start: Start) -> list[Row]:
    """Figs. 29-32: u_eq falls in the dip, by more in RFCDM than in RM."""
    w = dip_windows(times)
    rows = []
    for name, var, sel, fig in PARTS:
        v = {m: (_ueq(ds, var, sel, w["rated"]), _ueq(ds, var, sel, w["plateau"]))
             for m, ds in (("RFCDM", rf), ("RM", rm))}
        drop = {m: a - b for m, (a, b) in v.items()}
        falls = all(b < a * (1 - RESOLUTION) for a, b in v.values())
        more = drop["RFCDM"] > drop["RM"] * (1 + RESOLUTION)
        reason = "falls in both, by more in RFCDM" if falls and more else ""
        verdict: Verdict = "agrees" if falls and more else "differs: unexplained"
        if falls and not more and name == "the sun":
            ax = (_axial_share(rf, w["rated"]), _axial_share(rm, w["rated"]))
            if min(ax) >= AXIAL:
                verdict = "differs: explained"
                reason = (f"the sun's u_eq is its axial float on the 1e8 N/m spline (axial "
                          f"share {ax[0]:.4f} RFCDM, {ax[1]:.4f} RM at rated torque; "
                          "DESIGN.md 3.2), the same spring and helix force in both models")
        if not reason:
            reason = "no fall in the dip" if not falls else "the RM falls as much or more"
        rows.append(Row(
            "torque", f"{fig} dip: u_eq of {name}",
            "reduced by the dip, more remarkably in RFCDM than RM (section 4.3.2, Figs. "
            "29-32)", "; ".join(f"{m} {1e6 * a:.2f} -> {1e6 * b:.2f} um" for m, (a, b)
                                in v.items()) + f" (mean u_eq rated {_fmt(w['rated'])}, "
            f"plateau {_fmt(w['plateau'])}; dynamics from the quasi-static start)",
            f"fall RFCDM / RM = {drop['RFCDM'] / drop['RM']:.3f}",
            f"falls in both beyond {100 * RESOLUTION:g} %; RFCDM's fall > RM's beyond "
            f"{100 * RESOLUTION:g} %", verdict, reason, start, float("nan"),
            drop["RFCDM"] / drop["RM"]))
    return rows


def _fmt(w: tuple[float, float]) -> str:
    return f"{w[0]:.3g}-{w[1]:.3g} s"


def mesh_load_row(rf: xr.Dataset, rm: xr.Dataset, times: Sequence[float],
                  torques: Sequence[float], start: Start) -> Row:
    """Fig. 33: planet 1's ring-planet mesh load falls with the torque in both models."""
    w = dip_windows(times)
    low = float(torques[2]) / float(torques[0])
    ratio, swing = {}, {}
    for m, ds in (("RFCDM", rf), ("RM", rm)):
        f = ds["mesh_load"].sel(mesh="ring_planet", planet=1)
        a = float(metrics.select_window(f, w["rated"]).mean())
        ratio[m] = float(metrics.select_window(f, w["plateau"]).mean()) / a
        on = metrics.select_window(ds["tooth_load"].sel(mesh="ring_planet", planet=1),
                                   w["onset"])
        swing[m] = float((on.max("time") - on.min("time")).mean())
    follows = all(abs(r / low - 1) <= RESOLUTION for r in ratio.values())
    same = abs(ratio["RFCDM"] / ratio["RM"] - 1) <= 0.01
    verdict: Verdict = "differs: explained" if follows and same else "differs: unexplained"
    reason = ("the mean mesh loads are fixed by the torque balance (sum of F r_b cos beta_b "
              "= T, tests/test_rfcdm.py to 1e-9): measured plateau / rated "
              f"{ratio['RFCDM']:.4f} RFCDM, {ratio['RM']:.4f} RM, so they cannot fall more in "
              "one model; the onset tooth-load swing is "
              f"{100 * (swing['RFCDM'] / swing['RM'] - 1):+.1f} % in RFCDM") \
        if verdict == "differs: explained" else "the mesh load does not follow the torque"
    return Row(
        "torque", "Fig. 33 dip: planet 1 ring-planet mesh load",
        "reduced by the dip, more remarkably in RFCDM than RM (section 4.3.2, Fig. 33)",
        f"plateau / rated mean: RFCDM {ratio['RFCDM']:.4f}, RM {ratio['RM']:.4f} (torque "
        f"ratio {low:g}); tooth-load swing in the onset {_fmt(w['onset'])}: RFCDM "
        f"{1e-3 * swing['RFCDM']:.1f}, RM {1e-3 * swing['RM']:.1f} kN",
        f"RFCDM / RM fall {(1 - ratio['RFCDM']) / (1 - ratio['RM']):.4f}",
        f"each within {100 * RESOLUTION:g} % of the torque ratio", verdict, reason, start,
        low, ratio["RFCDM"])


def kgamma_rows(rf: xr.Dataset, rm: xr.Dataset, times: Sequence[float],
                start: Start) -> list[Row]:
    """Fig. 35: the dip's onset raises max K_gamma (ring-planet, Eq. 36) over the rated."""
    w = dip_windows(times)
    rows = []
    for m, ds in (("RFCDM", rf), ("RM", rm)):
        kg = {k: float(metrics.load_sharing(metrics.select_window(ds, v)).max())
              for k, v in w.items()}
        up = (kg["onset"] - 1) / (kg["rated"] - 1)
        ok = up > 1 + RESOLUTION
        rows.append(Row(
            "torque", f"Fig. 35 dip: max K_gamma ({m})",
            "the dip sharply enlarges K_gamma of the ring-planet meshes (section 4.3.2, "
            "Fig. 35)", f"max K_gamma rated {kg['rated']:.5f}, onset {kg['onset']:.5f}, "
            f"plateau {kg['plateau']:.5f}, recovery {kg['recovery']:.5f} ({m})",
            f"onset excess x {up:.2f}",
            f"onset K_gamma - 1 above the rated beyond {100 * RESOLUTION:g} %",
            "agrees" if ok else "differs: unexplained",
            "the fall breaks the force balance, the planets' loads part transiently" if ok
            else "no rise at the onset", start, float("nan"), kg["onset"]))
    return rows


def _swing(tl: xr.DataArray) -> np.ndarray:
    """Range (max - min) of each slot's tooth load over the window, (slot,) [N]."""
    return np.asarray((tl.max("time") - tl.min("time")).values, dtype=float)


def drop_rows(rf: xr.Dataset, rm: xr.Dataset, times: Sequence[float], start: Start
              ) -> list[Row]:
    """Fig. 34: loss of contact in the ring-planet meshes after the drop; the tooth loads'
    swing of RFCDM against RM and SD."""
    t_fall, t_end = float(times[1]), float(times[2])
    before, after = (0.0, t_fall), (t_end, float(rf["time"].values[-1]))
    sep = {}
    for m, ds in (("RFCDM", rf), ("RM", rm)):
        s = ds["separated"].sel(mesh="ring_planet")
        sep[m] = (int(metrics.select_window(s, before).sum()),
                  int(metrics.select_window(s, after).sum()),
                  float(ds["slice_force"].min()),
                  float(metrics.load_sharing(metrics.select_window(ds, after)).max()))
    ok = all(b == 0 and a > 0 and f >= 0 for b, a, f, _ in sep.values())
    rows = [Row(
        "torque", "Fig. 34 drop: ring-planet loss of contact",
        "ring-planet tooth loads below zero at some time, i.e. loss of contact (section "
        "4.3.2, Fig. 34; linear contact law)",
        "; ".join(f"{m}: separated planet-samples {b} before, {a} after the drop, min slice "
                  f"force {f:.3g} N, max K_gamma after {k:.3f}" for m, (b, a, f, k)
                  in sep.items()), "separation, no tension",
        "ring-planet separations after the drop, none before; no negative slice force",
        "agrees" if ok else "differs: unexplained",
        ("the loss of contact as the paper's; planetflex's contact law separates instead of "
         "carrying tension (solver.contact_loss = false gives the paper's negative loads, "
         "tests/test_drop_profile.py)") if ok else "no loss of contact after the drop",
        start)]
    pick = {"RFCDM": rf["tooth_load"], "RM": rm["tooth_load"], "SD": rf["sd_tooth_load"]}
    sw = {k: _swing(metrics.select_window(v.sel(mesh="ring_planet", planet=1), after))
          for k, v in pick.items()}
    for other in ("RM", "SD"):
        ratio = sw["RFCDM"] / sw[other]
        more = bool(np.all(ratio > 1 + RESOLUTION))
        slots = ", ".join(f"slot {k + 1} {1e-3 * a:.1f} / {1e-3 * b:.1f} kN"
                          for k, (a, b) in enumerate(zip(sw["RFCDM"], sw[other], strict=True)))
        rows.append(Row(
            "torque", f"Fig. 34 drop: tooth loads vary more in RFCDM than {other}",
            "tooth loads vary most significantly in RFCDM than in RM and SD (section 4.3.2, "
            "Fig. 34)", f"range of planet 1's ring-planet tooth loads after the drop "
            f"({_fmt(after)}), RFCDM / {other}: {slots}"
            + ("; SD splits the RFCDM's own mesh load (Eq. 35)" if other == "SD" else ""),
            "RFCDM / " + other + " = " + " / ".join(f"{r:.3f}" for r in ratio),
            f"RFCDM above {other} beyond {100 * RESOLUTION:g} % in every slot",
            "agrees" if more else "differs: unexplained",
            f"the RFCDM swings more than {other}" if more else
            f"{other} swings as much or more in a slot; no reason shown", start,
            float("nan"), float(ratio.min())))
    return rows
