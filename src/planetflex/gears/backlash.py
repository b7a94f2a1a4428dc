"""Normal backlash of the sun-planet and ring-planet meshes (ISO 21771, ISO/TR 10064-2).

The backlash is the free play along the flank normal between the coast flanks when the
drive flanks touch. It comes from the tooth-thickness allowances (``gears.*.
tooth_thickness_allowance``, normal arc at the reference circle) and from a centre distance
larger (external pair) or smaller (internal pair) than the zero-backlash one of the profile
shifts. Exact involute form, at the operating pitch circle of pressure angle alpha_wt
(``cos alpha_wt = (r_b1 +- r_b2)/a``):

* external tooth thickness at radius r: ``s(r) = 2 r (s_t/(2 r_ref) + inv alpha_t - inv
  alpha(r))``; internal (ring) tooth: ``s(r) = 2 r (s_t/(2 r_ref) - inv alpha_t + inv
  alpha(r))``, its space width ``2 pi r/z - s(r)``;
* circumferential backlash on the operating pitch circles (they roll on each other, so
  arcs on both are equal): external ``j_wt = 2 pi r_w1/z1 - s_1(r_w1) - s_2(r_w2)``,
  internal ``j_wt = e_ring(r_w2) - s_planet(r_w1)``;
* along the line of action ``j_bt = j_wt cos alpha_wt``, normal ``j_bn = j_bt cos beta_b``.

Its linear form (ISO/TR 10064-2 Eqs. for j_bn) is ``j_bn = (A_sn1 + A_sn2) cos alpha_n +
2 (a - a_0) sin alpha_wt cos beta_b`` (minus for the internal pair); tests check both.
"""

from __future__ import annotations

import math

from planetflex.gears.geometry import Gear, GearMesh, StageGeometry
from planetflex.gears.involute import inv


def _thickness(g: Gear, r: float) -> float:
    """Transverse arc tooth thickness of ``g`` at radius ``r`` (allowance included)."""
    at_r = math.acos(g.base_radius / r)
    half = g.transverse_tooth_thickness / (2 * g.reference_radius)
    ia, ir = float(inv(g.transverse_pressure_angle)), float(inv(at_r))
    return 2 * r * (half - ia + ir) if g.internal else 2 * r * (half + ia - ir)


def normal_backlash(mesh: GearMesh) -> float:
    """Normal backlash j_bn [m] of ``mesh`` (module docstring); < 0 means the teeth do not
    fit at that centre distance (interference of the coast flanks)."""
    a = mesh.center_distance
    g1, g2 = mesh.gear_b, mesh.gear_a           # planet, then sun or ring
    alpha_w = mesh.operating_pressure_angle
    rw1 = g1.base_radius / math.cos(alpha_w)
    rw2 = g2.base_radius / math.cos(alpha_w)
    if mesh.internal:
        assert abs((rw2 - rw1) - a) < 1e-9 * a
        space = 2 * math.pi * rw2 / g2.teeth - _thickness(g2, rw2)
        j_wt = space - _thickness(g1, rw1)
    else:
        assert abs((rw2 + rw1) - a) < 1e-9 * a
        j_wt = 2 * math.pi * rw1 / g1.teeth - _thickness(g1, rw1) - _thickness(g2, rw2)
    return j_wt * math.cos(alpha_w) * math.cos(g1.base_helix_angle)


def stage_backlash(geom: StageGeometry) -> tuple[float, float]:
    """(sun-planet, ring-planet) normal backlash [m]."""
    return normal_backlash(geom.sun_planet), normal_backlash(geom.ring_planet)
