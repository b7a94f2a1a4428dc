"""Figs. 19 and 27: tooth loads, their shape, and the stiffness decomposition (Eq. 35).

Fig. 19 (section 4.1.3) compares the tooth loads of a "degraded RFCDM" (ring and carrier
rigid: planetflex's RM) with an FE model; the paper says of them (section 4.3.1, on Fig. 26)
"the tooth load shape in sun-planet meshes behaves as narrow and tall, and the tooth load
shape in ring-planet meshes behaves as wide and short, which is similar to the results of
FEM (see Fig. 19)". Measured here: the share of a slot's period in which its tooth carries
load (closed form: eps_gamma / L, the total contact ratio of Table 2 over the L = 2 slots of
a mesh) and the mean tooth load while loaded (the same load area over a shorter time is
taller).

Fig. 27 (section 4.3.1) compares the tooth loads of RFCDM and RM with the stiffness
decomposition SD (Eq. 35: the RFCDM's mesh load split over the engaged pairs in the ratio of
their stiffness): "the tooth loads calculated by RM are more similar to those of SD, and the
tooth load changes in RFCDM behave irregularly due to the comprehensive influences of
structural deformations". Measured: d = RMS(F_tooth - F_SD) / RMS(F_tooth) over the samples,
planets and slots of a mesh, SD from the RFCDM run (``sd_tooth_load``, results/metrics.py),
at the same instants.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from planetflex.validation.rows import Row, Start, Verdict

#: the loaded share of a slot against eps_gamma / L (absolute; measured RM dynamics at rated
#: torque, 0.3 s: sun-planet 0.9034 vs 0.90325, ring-planet 0.9834 vs 0.9834)
SHARE_TOL = 0.01
#: two deviations from SD are ordered only beyond this relative difference
RESOLUTION = 0.02
MESH = {"sun_planet": "sun-planet", "ring_planet": "ring-planet"}


def loaded_share(ds: xr.Dataset, mesh: str) -> float:
    """Share of the samples x planets x slots in which the slot's tooth carries load."""
    tl = np.asarray(ds["tooth_load"].sel(mesh=mesh).values, dtype=float)
    return float(np.mean(tl > 0.0))


def shape_row(rm: xr.Dataset, contact_ratio: dict[str, float], start: Start, how: str) -> Row:
    """Fig. 19: sun-planet tooth loads narrower and taller than ring-planet ones (RM)."""
    slots = rm.sizes["slot"]
    share = {m: loaded_share(rm, m) for m in MESH}
    expect = {m: contact_ratio[m] / slots for m in MESH}
    tl = rm["tooth_load"]
    height = {m: float(tl.sel(mesh=m).where(tl.sel(mesh=m) > 0).mean()) for m in MESH}
    peak = {m: float(tl.sel(mesh=m).max()) for m in MESH}
    err = max(abs(share[m] - expect[m]) for m in MESH)
    narrow = share["sun_planet"] < share["ring_planet"]
    tall = height["sun_planet"] > height["ring_planet"] * (1 + RESOLUTION)
    ok = narrow and tall and err <= SHARE_TOL
    verdict: Verdict = "agrees" if ok else "differs: unexplained"
    return Row(
        "toothloads", "Fig. 19 tooth-load shape: sun-planet narrow and tall, ring-planet wide "
        "and short", "sun-planet narrow and tall, ring-planet wide and short (section 4.3.1 "
        "on Figs. 19, 26; degraded RFCDM = RM)",
        f"loaded share of a slot: sun-planet {share['sun_planet']:.4f}, ring-planet "
        f"{share['ring_planet']:.4f} (eps_gamma / {slots} = {expect['sun_planet']:.4f} / "
        f"{expect['ring_planet']:.4f}, Table 2); mean tooth load while loaded "
        f"{1e-3 * height['sun_planet']:.1f} / {1e-3 * height['ring_planet']:.1f} kN; peaks "
        f"{1e-3 * peak['sun_planet']:.1f} / {1e-3 * peak['ring_planet']:.1f} kN ({how})",
        f"share vs eps_gamma/L {err:.4f} at most; height ratio "
        f"{height['sun_planet'] / height['ring_planet']:.4f}",
        f"sun share < ring share, each within {SHARE_TOL:g} of eps_gamma/L; sun mean height "
        f"> ring's beyond {100 * RESOLUTION:g} %", verdict,
        ("widths as the contact ratios give; the peaks are equal (in single contact a tooth "
         "carries the mesh load, and a planet's moment balance makes its sun and ring mesh "
         "loads equal), so 'tall' holds for the mean height") if ok else
        "the tooth-load widths or heights do not order as the paper's", start,
        expect["sun_planet"], share["sun_planet"])


def sd_deviation(ds: xr.Dataset, sd: xr.DataArray, mesh: str) -> float:
    """d = RMS(F_tooth - F_SD) / RMS(F_tooth) of ``mesh`` over samples, planets, slots."""
    tl = np.asarray(ds["tooth_load"].sel(mesh=mesh).values, dtype=float)
    s = np.asarray(sd.sel(mesh=mesh).values, dtype=float)
    return float(np.sqrt(np.mean((tl - s) ** 2)) / np.sqrt(np.mean(tl ** 2)))


def sd_rows(rf: xr.Dataset, rm: xr.Dataset, start: Start, how: str) -> list[Row]:
    """Fig. 27: RM tooth loads closer to SD (from the RFCDM's mesh loads) than RFCDM's."""
    if rf.sizes != rm.sizes or not np.allclose(rf[_dim(rf)].values, rm[_dim(rm)].values):
        raise ValueError("RFCDM and RM samples differ: SD needs the same instants")
    sd = rf["sd_tooth_load"]
    rows = []
    for mesh, label in MESH.items():
        d_rf, d_rm = sd_deviation(rf, sd, mesh), sd_deviation(rm, sd, mesh)
        d_own = sd_deviation(rm, rm["sd_tooth_load"], mesh)
        ok = d_rm < d_rf * (1 - RESOLUTION)
        rows.append(Row(
            "toothloads", f"Fig. 27 {label} tooth loads: RM closer to SD than RFCDM",
            "RM more similar to SD; RFCDM irregular from structural deformations (section "
            "4.3.1, Fig. 27)",
            f"d = RMS(F - F_SD)/RMS(F): RFCDM {d_rf:.4f}, RM {d_rm:.4f} (RM against its own "
            f"SD {d_own:.4f}); SD from the RFCDM mesh loads (Eq. 35), {how}",
            f"d_RM / d_RFCDM = {d_rm / d_rf:.3f}",
            f"d_RM below d_RFCDM beyond {100 * RESOLUTION:g} %",
            "agrees" if ok else "differs: unexplained",
            "the rigid ring and carrier load the pairs of a mesh in their stiffness ratio; "
            "the flexible ones do not" if ok else "RM is not closer to SD", start,
            float("nan"), d_rm / d_rf))
    return rows


def _dim(ds: xr.Dataset) -> str:
    return "time" if "time" in ds.dims else "angle"
