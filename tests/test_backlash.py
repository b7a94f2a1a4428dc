"""Normal backlash (gears/backlash.py) against the linear forms of ISO/TR 10064-2.

j_bn = (A_sn1 + A_sn2) cos alpha_n from the tooth-thickness allowances, and
+- 2 (a - a_0) sin alpha_wt cos beta_b from the centre distance (+ external, - internal),
with a_0 the zero-backlash centre distance of the profile shifts (ISO 21771 involute
function equation), where the backlash is zero.
"""

from __future__ import annotations

import math

import pytest

from planetflex.config import load_config
from planetflex.gears.backlash import stage_backlash
from planetflex.gears.geometry import stage_geometry


def _geo(**over: object):  # noqa: ANN202
    return stage_geometry(load_config(overrides=over).gears)


def test_zero_backlash_at_the_centre_distance_of_the_shifts() -> None:
    # the sun-planet pair sets the centre distance; the ring-planet shifts give one 0.4 um
    # away (docs/validation.md), i.e. 2 x 0.4e-6 x sin(alpha_wt) cos(beta_b) of backlash
    geo = _geo()
    j_sp, j_rp = stage_backlash(geo)
    assert abs(j_sp) < 1e-12
    assert 0.0 < j_rp < 5e-7


@pytest.mark.parametrize("gear", ["sun", "planet", "ring"])
def test_allowances_add_cos_alpha_n_each(gear: str) -> None:
    geo0 = _geo()
    A = 1.5e-4
    geo = _geo(**{f"gears.{gear}.tooth_thickness_allowance": A})
    an = geo.planet.normal_pressure_angle
    d = [b - b0 for b, b0 in zip(stage_backlash(geo), stage_backlash(geo0), strict=True)]
    want_sp = A * math.cos(an) if gear in ("sun", "planet") else 0.0
    want_rp = A * math.cos(an) if gear in ("ring", "planet") else 0.0
    assert d[0] == pytest.approx(want_sp, rel=1e-9, abs=1e-15)
    assert d[1] == pytest.approx(want_rp, rel=1e-9, abs=1e-15)


def test_centre_distance_term_converges_to_the_linear_form() -> None:
    """The exact involute backlash approaches the linear form with an O(da^2) remainder:
    the relative deviation falls 10x for a 10x smaller da."""
    geo0 = _geo()
    a0 = geo0.center_distance
    b0 = stage_backlash(geo0)
    cb = math.cos(geo0.planet.base_helix_angle)
    errs = []
    for da in (1e-4, 1e-5):
        geo = _geo(**{"gears.center_distance": a0 + da})
        b = stage_backlash(geo)
        lin = (2 * da * math.sin(geo0.sun_planet.operating_pressure_angle) * cb,
               -2 * da * math.sin(geo0.ring_planet.operating_pressure_angle) * cb)
        errs.append([abs((bi - b0i) / li - 1) for bi, b0i, li in zip(b, b0, lin, strict=True)])
    for m in range(2):
        assert errs[0][m] < 1e-2
        assert errs[1][m] == pytest.approx(errs[0][m] / 10, rel=0.05)
