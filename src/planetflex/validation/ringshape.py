"""Figs. 17 and 24: the ring's deformed shape and a ring tooth's response, by order.

The paper (section 4.1.2, Fig. 17) states that under rated torque "the overall force balance
positions of all ring teeth are in a shape of a pentagram and will rotate counterclockwise
with the carrier", from "the extrusion deformations of the ring gear when the ring gear
simultaneously contacts five planets"; and (section 4.3.1, Fig. 24) that the ring tooth's
vibration displacement superposes "low-frequency large-amplitude fluctuations ... caused by
the alternating planet-ring meshes, therefore, there are five peaks (Np = 5) as the carrier
rotates 2 pi rad" and "high-frequency vibrations ... due to the inner excitations caused by
the time-varying mesh parameters".

Measured here on the RFCDM: the radial displacement u_r = u_x cos phi + u_y sin phi of the 93
ring-tooth masters (global frame, phi the tooth's angle, DESIGN.md 3.0). Fig. 17: its Fourier
orders over the teeth at each quasi-static angle (the dominant order and the angle of its
lobes, which must advance with the carrier). Fig. 24: tooth 1's u_r over a carrier
revolution, by order per revolution (quasi-static), and its amplitude spectrum over one
revolution of dynamics (the low-frequency line at Np f_c, the high-frequency one at a mesh
harmonic k f_m).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from planetflex.results import metrics
from planetflex.validation.rows import Row, Verdict

#: the dominant order must be at least this many times every other order 1..11 (measured
#: on the coarse CI mesh: > 3 at theta_c = 0, tests/test_rfcdm.py)
DOMINANCE = 3.0
#: lobe advance per unit carrier angle: 1 within this (the pentagram turns with the carrier)
SLOPE_TOL = 0.05
ORDERS = 11


def radial(ds: xr.Dataset, var: str = "ring_tooth_displacement") -> np.ndarray:
    """u_r of every ring-tooth master over the samples, (sample, tooth) [m]."""
    u = np.asarray(ds[var].values, dtype=float)                      # (n, zr, 3)
    zr = u.shape[1]
    phi = 2.0 * math.pi * np.arange(zr) / zr
    return np.asarray(u[..., 0] * np.cos(phi) + u[..., 1] * np.sin(phi))


def _orders(ur: np.ndarray) -> np.ndarray:
    """Complex Fourier coefficients of u_r over the teeth, orders 0..ORDERS, (sample, order)."""
    c = np.fft.rfft(ur - ur.mean(axis=-1, keepdims=True), axis=-1) / ur.shape[-1]
    return np.asarray(c[..., :ORDERS + 1])


def shape_rows(qs: xr.Dataset, planets: int) -> list[Row]:
    """Fig. 17 on a quasi-static RFCDM sweep over a revolution: dominant circumferential order
    of the ring's radial deformation at every angle, and the turn of its lobes per carrier
    angle."""
    c = _orders(radial(qs))
    amp = np.abs(c)
    dom = 1 + np.argmax(amp[:, 1:], axis=1)
    others = np.delete(amp[:, 1:], planets - 1, axis=1).max(axis=1)
    ratio = amp[:, planets] / others
    n = int(dom.size)
    ok = bool(np.all(dom == planets) and ratio.min() >= DOMINANCE)
    verdict: Verdict = "agrees" if ok else "differs: unexplained"
    rows = [Row(
        "ringshape", "Fig. 17 ring shape: circumferential order",
        f"pentagram, order Np = {planets} (section 4.1.2, Fig. 17; rated torque)",
        f"order {planets} dominant at {int(np.sum(dom == planets))}/{n} angles; its amplitude "
        f"{1e6 * amp[:, planets].min():.2f} .. {1e6 * amp[:, planets].max():.2f} um, "
        f"{ratio.min():.1f} x the next order 1-{ORDERS} at least (quasi-static RFCDM, {n} "
        f"angles over a revolution)", f"min ratio {ratio.min():.2f}",
        f"order Np dominant at every angle and >= {DOMINANCE:g} x every other order "
        f"1-{ORDERS}", verdict, "as the paper's" if ok else "another order dominates",
        "quasistatic", float(planets), float(ratio.min()))]
    # lobe angle of order Np: u_r ~ cos(Np (phi - lobe)), lobe = -arg(c) / Np, unwrapped on
    # the lobe period 2 pi / Np against the carrier angle
    theta = np.asarray(qs["theta_c"].values if "theta_c" in qs else qs["angle"].values, float)
    lobe = np.unwrap(-np.angle(c[:, planets])) / planets
    slope = float(np.polyfit(theta - theta[0], lobe, 1)[0])
    ok2 = abs(slope - 1.0) <= SLOPE_TOL
    rows.append(Row(
        "ringshape", "Fig. 17 ring shape turns with the carrier",
        "rotates counterclockwise with the carrier (section 4.1.2, Fig. 17 at 2 pi/10, "
        "2 pi/5)", f"order-{planets} lobes advance {slope:.4f} rad per rad of carrier "
        f"(fit over {n} angles)", f"{slope - 1.0:+.4f}", f"|slope - 1| <= {SLOPE_TOL:g}",
        "agrees" if ok2 else "differs: unexplained",
        "the lobes follow the planets" if ok2 else "the lobes do not follow the carrier",
        "quasistatic", 1.0, slope))
    return rows


def tooth_order_row(qs: xr.Dataset, planets: int) -> Row:
    """Fig. 24, the low-frequency part: tooth 1's u_r over a quasi-static revolution, by
    order per revolution (orders 1..9 resolved by 20 angles)."""
    ur = radial(qs)[:, 0]
    amp = np.abs(np.fft.rfft(ur - ur.mean())) / ur.size
    top = min(9, amp.size - 1)
    dom = 1 + int(np.argmax(amp[1:top + 1]))
    nxt = float(np.delete(amp[1:top + 1], dom - 1).max())
    ok = dom == planets
    return Row(
        "ringshape", "Fig. 24 ring tooth 1: peaks per revolution",
        f"{planets} peaks per carrier revolution (Np; section 4.3.1, Fig. 24)",
        f"dominant order {dom} per revolution, {1e6 * amp[dom]:.2f} um, {amp[dom] / nxt:.1f} x "
        f"the next of orders 1-{top} (radial, quasi-static RFCDM, {ur.size} angles)",
        f"order {dom - planets:+d}", f"dominant order = Np among 1-{top}",
        "agrees" if ok else "differs: unexplained",
        "as the paper's" if ok else "another order dominates", "quasistatic",
        float(planets), float(dom))


def tooth_spectrum_row(dyn: xr.Dataset, planets: int) -> Row:
    """Fig. 24 over one revolution of dynamics: the largest line of tooth 1's u_r (mean
    removed, Hann) at Np f_c within half a bin (the five peaks per revolution; the bin of one
    revolution is f_c, so the neighbouring orders Np +- 1 fail). The content above
    f_m / 2 is reported (its largest line off the harmonics of Np f_c and the f_m line) but
    given no verdict: a ring tooth meshes only while a planet passes it, so its response
    above f_m / 2 is the harmonics of that passing pulse."""
    t = np.asarray(dyn["time"].values, dtype=float)
    ur = radial(dyn)[:, 0]
    f, a = metrics.amplitude_spectrum(ur, float(np.median(np.diff(t))), remove_mean=True)
    fm = metrics.mesh_frequency(dyn)
    fp = planets * fm / metrics.ring_teeth(dyn)                      # Np f_c
    bin_hz = 1.0 / (t[-1] - t[0])
    low = float(f[np.argmax(a)])
    ok = abs(low - fp) <= 0.5 * bin_hz
    off = (f > 0.5 * fm) & (np.abs(f - fp * np.rint(f / fp)) > 1.01 * bin_hz)
    hi = (f > 0.5 * fm)
    at_fm = float(a[np.argmin(np.abs(f - fm))])
    return Row(
        "ringshape", "Fig. 24 ring tooth 1: spectrum over a revolution",
        "low-frequency large-amplitude fluctuation, five peaks per revolution (Np), plus "
        "high-frequency vibration (section 4.3.1, Fig. 24)",
        f"largest line {low:.3f} Hz ({1e6 * float(a.max()):.2f} um; Np f_c = {fp:.3f} Hz); "
        f"above f_m/2 largest {1e6 * float(a[hi].max()):.3f} um (harmonics of Np f_c), off "
        f"them {1e6 * float(a[off].max()):.3f} um, at f_m {1e6 * at_fm:.4f} um; radial, "
        f"RFCDM, one revolution of dynamics from the quasi-static start, bin {bin_hz:.3f} Hz",
        f"{low - fp:+.3f} Hz", "largest line within half a bin of Np f_c (the high-frequency "
        "part reported, no verdict)", "agrees" if ok else "differs: unexplained",
        "five peaks per revolution as the paper's" if ok else "the largest line is not at "
        "Np f_c", "quasistatic", fp, low)
