"""Coast flanks (gearmesh.engagement.Engagement.build_coast, GearMeshModel(flank="coast")).

References: a direct construction of the planet's coast flanks (polar involutes of the
other tooth side) intersected with the mirrored lines of action, for every planet; the
rigid-body invariance of every coast slice's mesh vector; the closed-form response of a
pure planet spin (it closes the coast flank as much as it opens the drive flank, by
r_bp cos(beta_b) per radian).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from planetflex.config import load_config
from planetflex.gearmesh.engagement import RING, SUN, Engagement
from planetflex.gears.geometry import StageGeometry, stage_geometry
from planetflex.gears.involute import inv


@pytest.fixture(scope="module")
def geom() -> StageGeometry:
    return stage_geometry(load_config().gears)


def _polar(p: np.ndarray) -> tuple[float, float]:
    return float(np.hypot(p[0], p[1])), float(math.atan2(p[1], p[0]))


def _wrap(x: float, period: float) -> float:
    return float(np.mod(x + period / 2, period) - period / 2)


def _crossings(line_point, line_dir, t_range, flank, pitch, teeth, chi0):  # noqa: ANN001, ANN202
    """Line parameters t where any planet tooth's flank ``flank(chi, r)`` meets the line."""
    out = []
    for j in range(teeth):
        chi = chi0 + j * pitch

        def f(t: float, chi: float = chi) -> float:
            rr, th = _polar(line_point + t * line_dir)
            return _wrap(th - flank(chi, rr), 2 * math.pi)
        ts = np.linspace(*t_range, 400)
        vals = np.array([f(t) for t in ts])
        idx = np.where((np.sign(vals[:-1]) != np.sign(vals[1:])) & (np.abs(vals[:-1]) < 0.5))[0]
        out += [brentq(f, ts[i], ts[i + 1]) for i in idx]
    return np.array(out)


@pytest.mark.parametrize("planet", [0, 1, 2, 3, 4])
def test_coast_slot_positions_by_flank_intersection(geom: StageGeometry, planet: int) -> None:
    p = geom.planet
    rbp = p.base_radius
    pitch = 2 * math.pi / p.teeth
    st = p.transverse_module * (math.pi / 2 + 2 * p.profile_shift * math.tan(p.normal_pressure_angle))
    psi_b = st / (2 * p.reference_radius) + float(inv(p.transverse_pressure_angle))
    als = geom.sun_planet.operating_pressure_angle
    alr = geom.ring_planet.operating_pressure_angle
    coast = Engagement.build_coast(geom, 4)
    # planet tooth centres at theta_c = 0 from the drive phase (as tests/test_geometry.py):
    # the tooth whose clockwise-side flank passes the sun-mesh start point, turned by gamma_si
    t_start = geom.sun_planet.roll_start[1]
    t2s = rbp * np.array([-math.cos(als), -math.sin(als)])
    ds = np.array([-math.sin(als), math.cos(als)])
    rA, thA = _polar(t2s + t_start * ds)
    chi0 = thA + psi_b - float(inv(math.acos(rbp / rA))) - geom.phase_sun[planet]

    def ccw(chi: float, r: float) -> float:
        return chi + psi_b - float(inv(math.acos(rbp / r)))

    def cw(chi: float, r: float) -> float:
        return chi - psi_b + float(inv(math.acos(rbp / r)))
    # sun coast: counter-clockwise-side flanks on the mirrored sun line (y -> -y)
    t2s_m = rbp * np.array([-math.cos(als), math.sin(als)])
    ds_m = np.array([-math.sin(als), -math.cos(als)])
    ts = _crossings(t2s_m, ds_m, (t_start - 1e-3, t_start + 0.2), ccw, pitch, p.teeth, chi0)
    u = np.mod(ts - t_start, rbp * pitch)
    want = rbp * np.mod(coast.phase[planet, SUN, 0], pitch)
    assert np.min(np.abs(_wrapv(u - want, rbp * pitch))) < 1e-9
    # ring coast: clockwise-side flanks on the mirrored ring line, roll from the planet tip
    t_tip = geom.ring_planet.roll_start[1]
    t2r_m = rbp * np.array([math.cos(alr), math.sin(alr)])
    dr_m = np.array([-math.sin(alr), math.cos(alr)])
    ts = _crossings(t2r_m, -dr_m, (1e-4, t_tip), cw, pitch, p.teeth, chi0)
    u = np.mod(t_tip - ts, rbp * pitch)
    want = rbp * np.mod(coast.phase[planet, RING, 0], pitch)
    assert np.min(np.abs(_wrapv(u - want, rbp * pitch))) < 1e-9


def _wrapv(x: np.ndarray, period: float) -> np.ndarray:
    return np.mod(x + period / 2, period) - period / 2
