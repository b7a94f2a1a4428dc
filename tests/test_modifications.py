"""Flank modifications and the position-dependent slice gap (issue 13; docs/model.md).

References:
* geometry: a planet turned by phi about its radial axis (a bearing offset, pin_errors.skew)
  moves its flank, at the slice's contact point P (planet frame) with normal n, by
  phi (P x n)_x = phi (P_y n_z - z n_y) towards the mating flank. On a spur gear (n_z = 0)
  that is linear in z alone: a helix angle modification C_Hbeta = phi n_y b on the planet's
  flanks cancels it; on a helical gear the term phi P_y(s) n_z is a profile angle
  modification as well. Shifting the planet coordinates by the offset maps one problem onto
  the other exactly, so the slice loads must agree to round-off;
* closed forms of ISO 21771 modifications (parabolic crowning, linear helix angle
  modification, end relief, linear tip relief in the roll length) evaluated at each slice's
  contact point from its distance to the gear centre (not from the code's roll mapping);
* the textbook load-sharing argument for tip relief on a spur pair with constant pair
  stiffness (S. L. Harris, Proc. IMechE 172 (1958) 87-112, "Harris maps"; J. D. Smith,
  Gear Noise and Vibration, 2nd ed., Marcel Dekker 2003, ch. 3; D. Palmer and M. Fish,
  AGMA 10FTM10 (2010)): with linear "long" relief of amount C on both tips, starting at the
  highest / lowest points of single-tooth contact, the static TE is w/c' in single contact
  and (w/c' + C)/2 in double contact, so its peak-to-peak over a mesh cycle is
  |w/c' - C| / 2 (the V-shaped Harris map: zero at C = w/c', the single-pair deflection).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from cli_inprocess import cli
from planetflex.config import load_config
from planetflex.errors import InputError
from planetflex.gearmesh.model import GearMeshModel
from planetflex.gears.geometry import StageGeometry, stage_geometry
from planetflex.runs.driver import run_quasistatic
from planetflex.solve.contract import SliceState
from planetflex.system.variants import build_system

UM = 1e-6
PHI = 2e-4           # pin skew [rad]
QS = {"solver.quasistatic_angles": 6, "solver.quasistatic_span": "mesh",
      "gears.stiffness.slices": 10}
SPUR = {"gears.helix_angle_deg": 0.0, "gears.center_distance": 0.76716}


def _qs(over: dict[str, object]) -> xr.Dataset:
    return run_quasistatic(load_config(overrides=over), "rm")


def _skew_compensation(g: StageGeometry, phi: float) -> dict[str, float]:
    """C_Hbeta and C_Halpha [um] on both planet flanks that cancel a skew phi (module
    docstring): n_y = -cos(beta_b) cos(alpha_w) in both meshes; n_z = -h sin(beta_b) (sun mesh),
    +h sin(beta_b) (ring mesh); P_y = P0_y + s d_y with d_y = cos(alpha_ws) and -cos(alpha_wr);
    the planet's sun flank rolls from its active root at s = 0, its ring flank from its tip."""
    bb, h, b = g.planet.base_helix_angle, g.planet.hand, g.face_width
    a_s = g.sun_planet.operating_pressure_angle
    a_r = g.ring_planet.operating_pressure_angle
    return {
        "modifications.planet_sun_flank.helix_angle_modification_um":
            -phi * math.cos(bb) * math.cos(a_s) * b / UM,
        "modifications.planet_ring_flank.helix_angle_modification_um":
            -phi * math.cos(bb) * math.cos(a_r) * b / UM,
        "modifications.planet_sun_flank.profile_angle_modification_um":
            phi * h * math.sin(bb) * math.cos(a_s) * g.sun_planet.path_length / UM,
        "modifications.planet_ring_flank.profile_angle_modification_um":
            -phi * h * math.sin(bb) * math.cos(a_r) * g.ring_planet.path_length / UM,
    }


def _rel(a: xr.Dataset, b: xr.Dataset) -> float:
    fa, fb = a.slice_force.values, b.slice_force.values
    return float(np.abs(fa - fb).max() / np.abs(fb).max())


def test_spur_pin_skew_is_cancelled_by_the_helix_angle_modification() -> None:
    base = {**QS, **SPUR}
    g = stage_geometry(load_config(overrides=base).gears)
    comp = {k: v for k, v in _skew_compensation(g, PHI).items() if "helix" in k}
    assert all(abs(v) > 80 for v in comp.values())          # about 90 um over 0.5 m
    ref = _qs(base)
    skew = {"pin_errors.skew": [PHI] * g.planets}
    tilted = _qs({**base, **skew})
    assert _rel(tilted, ref) > 0.2                           # the skew matters (0.33)
    fixed = _qs({**base, **skew, **comp})
    assert _rel(fixed, ref) < 1e-6                           # measured 3.5e-15
    # the wrong sign doubles the skew instead
    wrong = _qs({**base, **skew, **{k: -v for k, v in comp.items()}})
    assert _rel(wrong, ref) > 0.4                            # measured 0.67


def test_helical_pin_skew_is_cancelled_by_helix_and_profile_angle_modifications() -> None:
    g = stage_geometry(load_config(overrides=QS).gears)
    comp = _skew_compensation(g, PHI)
    ref = _qs(QS)
    skew = {"pin_errors.skew": [PHI] * g.planets}
    fixed = _qs({**QS, **skew, **comp})
    assert _rel(fixed, ref) < 1e-6                           # measured 4.2e-15
    # C_Hbeta alone leaves the profile part (n_z = sin(beta_b) of the normal is axial):
    # about 1 um of profile angle over the path, 0.8 % of the peak slice load
    helix_only = _qs({**QS, **skew, **{k: v for k, v in comp.items() if "helix" in k}})
    assert 2e-3 < _rel(helix_only, ref) < 3e-2               # measured 7.8e-3


def test_dynamic_slice_loads_follow_the_same_gaps() -> None:
    """The time step reads the gap at every step (it moves with the contact): a short RM run
    from the quasi-static state with the skew and its compensation gives the slice loads of
    the run with neither (the offset maps onto the gap exactly in dynamics too)."""
    from planetflex.runs.driver import run_dynamics

    base = {"gears.stiffness.slices": 10, "solver.start": "quasistatic",
            "solver.duration": 0.006, "output.every": 5}
    g = stage_geometry(load_config().gears)
    skew = {"pin_errors.skew": [PHI] * g.planets}
    ref = run_dynamics(load_config(overrides=base), "rm")
    fixed = run_dynamics(load_config(overrides={**base, **skew,
                                                **_skew_compensation(g, PHI)}), "rm")
    assert ref.attrs["steps"] == 200
    assert _rel(fixed, ref) < 1e-9                           # measured 4.4e-13
    assert float(np.abs(fixed.slice_gap).max()) > 50 * UM


# ------------------------------------------------------------------ gap closed forms

def _mesh(over: dict[str, object]) -> tuple[GearMeshModel, StageGeometry]:
    cfg = load_config(overrides={"gears.stiffness.slices": 10, **over})
    mesh = build_system(cfg, "rm").mesh
    assert isinstance(mesh, GearMeshModel)
    return mesh, stage_geometry(cfg.gears)


def _gaps(over: dict[str, object], angles: int = 7
          ) -> tuple[GearMeshModel, StageGeometry, np.ndarray, np.ndarray, np.ndarray]:
    """Gaps, slice positions and contact points of every slice at ``angles`` carrier angles
    over a mesh cycle: e (n, Np, 2, L, Nk), s (same), points (..., 3) in the planet frame."""
    mesh, g = _mesh(over)
    st = SliceState.empty(mesh.n_slices, mesh.width)
    es, ss, ps = [], [], []
    for th in 2 * math.pi / g.ring.teeth * np.arange(angles) / angles:
        mesh.evaluate(float(th), np.zeros(10_000), st)
        es.append(st.e.reshape(mesh.s.shape).copy())
        ss.append(mesh.s.copy())
        ps.append(mesh.contact_points(mesh.s))
    return mesh, g, np.array(es), np.array(ss), np.array(ps)


def test_helix_crowning_gives_its_parabola_at_every_slice() -> None:
    c_beta = 40.0
    mesh, g, e, _, _ = _gaps({"modifications.planet_sun_flank.helix_crowning_um": c_beta})
    z = mesh.engagement.z
    expect = c_beta * UM * (2 * z / g.face_width) ** 2        # ISO 21771: C_beta at the ends
    np.testing.assert_allclose(e[:, :, 0], np.broadcast_to(expect, e[:, :, 0].shape),
                               rtol=1e-12, atol=1e-18)       # measured 0 (exact in z)
    assert np.all(e[:, :, 1] == 0.0)                          # the ring mesh is untouched
    assert e[..., 0, :, 0].max() > 0.8 * c_beta * UM           # end slices near C_beta


def test_helix_angle_modification_and_end_relief_closed_forms() -> None:
    c_h, c_i, b_i, c_ii, b_ii = -30.0, 12.0, 0.1, 8.0, 0.06
    mesh, g, e, _, _ = _gaps({
        "modifications.ring.helix_angle_modification_um": c_h,
        "modifications.ring.end_relief_um": [c_i, c_ii],
        "modifications.ring.end_relief_length": [b_i, b_ii],
        "modifications.planet_ring_flank.end_relief_shape": "parabolic",
        "modifications.planet_ring_flank.end_relief_um": [c_i, 0.0],
        "modifications.planet_ring_flank.end_relief_length": [b_i, 0.0]})
    z, b = mesh.engagement.z, g.face_width
    lin_i = np.clip((b_i - (z + b / 2)) / b_i, 0, None)
    lin_ii = np.clip((b_ii - (b / 2 - z)) / b_ii, 0, None)
    ring = c_h * z / b + abs(c_h) / 2 + c_i * lin_i + c_ii * lin_ii
    planet = c_i * lin_i ** 2
    expect = (ring + planet) * UM
    assert expect[0] > expect[-1] > 0                        # C_Hbeta < 0: removes at face I
    np.testing.assert_allclose(e[:, :, 1], np.broadcast_to(expect, e[:, :, 1].shape),
                               rtol=1e-12, atol=1e-18)


def _contact_roll(points: np.ndarray, centre_x: float, base_radius: float) -> np.ndarray:
    """Roll length of the contact points from their distance to a gear centre (planet
    frame: sun and ring centre at (-a, 0), the planet's at the origin)."""
    r = np.hypot(points[..., 0] - centre_x, points[..., 1])
    return np.sqrt(r ** 2 - base_radius ** 2)


def test_tip_relief_is_linear_in_the_roll_length_from_its_start_diameter() -> None:
    g0 = stage_geometry(load_config().gears)
    c_a = 25.0
    d_start = 2 * g0.sun.tip_radius - 0.03                   # 15 mm radially below the tip
    mesh, g, e, s, p = _gaps({"modifications.sun.tip_relief_um": c_a,
                              "modifications.sun.tip_relief_diameter": d_start})
    rho = _contact_roll(p, -g.center_distance, g.sun.base_radius)
    rho_c = math.sqrt((d_start / 2) ** 2 - g.sun.base_radius ** 2)
    rho_a = math.sqrt(g.sun.tip_radius ** 2 - g.sun.base_radius ** 2)
    expect = c_a * UM * np.clip((rho - rho_c) / (rho_a - rho_c), 0, None)
    on = (s >= 0) & (s <= g.sun_planet.path_length)
    err = np.abs(e[:, :, 0] - expect[:, :, 0])[on[:, :, 0]]
    # linear interpolation on the gap grid rounds the kink at the start over one interval
    # (<= slope x spacing / 4 = 0.010 um); exact elsewhere (7.0e-15)
    spacing = float(mesh._gaps.spacing[0])  # type: ignore[union-attr]
    bound = c_a * UM / (rho_a - rho_c) * spacing / 4
    assert err.max() <= 1.01 * bound                          # measured 0.50 of it
    far = np.abs(rho - rho_c)[:, :, 0][on[:, :, 0]] > spacing
    assert err[far].max() < 1e-12 * c_a * UM
    assert expect[:, :, 0][on[:, :, 0]].max() > 0.9 * c_a * UM   # the tip is reached


def test_topography_table_of_a_plane_is_reproduced() -> None:
    g0 = stage_geometry(load_config().gears)
    mesh0 = g0.sun_planet
    rho = mesh0.roll(np.array([0.0, mesh0.path_length]))[1]       # the planet's active roll
    xi = np.degrees(rho / g0.planet.base_radius)
    axis = np.linspace(xi.min() - 5, xi.max() + 5, 4)
    face = np.array([-0.3, 0.0, 0.3])
    plane = 3.0 + 0.5 * (axis[:, None] - axis[0]) + 20.0 * face[None, :]
    mesh, g, e, s, p = _gaps({"modifications.planet_sun_flank.topography": {
        "roll_angle_deg": list(axis), "face": list(face), "values_um": plane.tolist()}})
    roll_deg = np.degrees(_contact_roll(p, 0.0, g.planet.base_radius) / g.planet.base_radius)
    z = p[..., 2]
    expect = (3.0 + 0.5 * (roll_deg - axis[0]) + 20.0 * z) * UM
    on = (s >= 0) & (s <= g.sun_planet.path_length)
    np.testing.assert_allclose(e[:, :, 0][on[:, :, 0]], expect[:, :, 0][on[:, :, 0]],
                               rtol=1e-9)                # bilinear of a plane: 1.4e-15


# ------------------------------------------------------------------ TE and tip relief

# a spur stage whose three planets mesh in phase, so every mesh carries a constant load
IN_PHASE = {"solver.quasistatic_angles": 48, "solver.quasistatic_span": "mesh",
            "gears.stiffness.slices": 4, "gears.helix_angle_deg": 0.0, "gears.planets": 3,
            "gears.sun.teeth": 33, "gears.planet.teeth": 30, "gears.ring.teeth": 93,
            "gears.sun.profile_shift": -0.3, "gears.planet.profile_shift": 0.3,
            "gears.ring.profile_shift": 0.3, "gears.ring.tip_diameter": 2.206}


def _approach(ds: xr.Dataset) -> np.ndarray:
    """Static TE of planet 1's sun-planet mesh along the line of action [m]: the approach of
    the two bodies, delta + e, at any loaded slice (spur: the same at every one)."""
    d = ds.slice_deflection.values[:, 0, 0]
    e = ds.slice_gap.values[:, 0, 0] if "slice_gap" in ds else np.zeros_like(d)
    x = np.where(ds.slice_force.values[:, 0, 0] > 0, d + e, np.nan)
    return np.asarray(np.nanmean(x.reshape(x.shape[0], -1), axis=1))


def test_tip_relief_lowers_the_static_te_as_the_harris_map_says() -> None:
    cfg = load_config(overrides=IN_PHASE)
    g = stage_geometry(cfg.gears)
    assert np.all(g.phase_sun == 0.0)
    ref = run_quasistatic(cfg, "rm")
    load = ref.mesh_load.values[:, :, 0]
    assert np.ptp(load) < 1e-9 * load.max()                  # constant mesh load
    x0 = _approach(ref)
    single, double = x0.max(), x0.min()                      # w/c' and the double-contact TE
    assert 0.5 < double / single < 0.6                       # constant c': 0.5 (PEM: 0.557)
    sp = g.sun_planet
    ra, rb = sp.roll(np.array([sp.path_length - sp.base_pitch, sp.base_pitch]))
    starts = {"sun": 2 * math.hypot(g.sun.base_radius, ra[0]),              # HPSTC, sun tip
              "planet_sun_flank": 2 * math.hypot(g.planet.base_radius, rb[1])}

    def relieved(c: float) -> float:
        over = {**IN_PHASE}
        for flank, d in starts.items():
            over[f"modifications.{flank}.tip_relief_um"] = c / UM
            over[f"modifications.{flank}.tip_relief_diameter"] = d
        ds = run_quasistatic(load_config(overrides=over), "rm")
        return float(np.ptp(_approach(ds)))

    pp0 = float(np.ptp(x0))
    half, full, over = (relieved(f * single) / pp0 for f in (0.5, 1.0, 1.5))
    # Harris: |w/c' - C| / 2 over w/(2c'): 0.5, 0, 0.5 for C = 0.5, 1, 1.5 w/c'
    assert abs(half - 0.5) < 0.06                            # measured 0.481
    assert full < 0.25 and full < half                       # measured 0.19 (k(s) varies)
    assert over > full + 0.2                                 # over-relief: measured 0.756


# ------------------------------------------------------------------ bad input

def _check(tmp_path: Path, text: str) -> subprocess.CompletedProcess[str]:
    p = tmp_path / "mods.toml"
    p.write_text(text)
    return cli("check", str(p))


@pytest.mark.parametrize(("text", "message"), [
    ("[modifications.sun]\ntip_relief_um = 20.0\ntip_relief_diameter = 0.95\n",
     "modifications.sun.tip_relief_diameter = 0.95: must lie inside the active flank of "
     "the sun"),
    ("[modifications.planet_ring_flank]\nroot_relief_um = 10.0\nroot_relief_diameter = 0.6\n",
     "modifications.planet_ring_flank.root_relief_diameter = 0.6: must lie inside the active "
     "flank of the planet"),
    ("[modifications.planet_sun_flank]\nhelix_crowning_um = 6000.0\n",
     "modifications.planet_sun_flank.helix_crowning_um = 6000.0: must be at most 1 % of the "
     "face width (5000 um)"),
    ("[modifications.ring.topography]\nroll_angle_deg = [10.0, 20.0, 30.0]\n"
     "face = [-0.25, 0.25]\nvalues_um = [[0.0, 1.0], [0.0, 1.0]]\n",
     "modifications.ring.topography.values_um = '2 rows': must have one row per roll angle "
     "(3 rows of 2)"),
    ("[modifications.ring.topography]\nroll_angle_deg = [10.0, 20.0]\n"
     "face = [-0.25, 0.25]\nvalues_um = [[0.0, 1.0], [0.0]]\n",
     "modifications.ring.topography.values_um[1] = '1 entries': must have one entry per face "
     "position (2)"),
])
def test_bad_modifications_are_one_line_errors_exit_2(tmp_path: Path, text: str,
                                                     message: str) -> None:
    out = _check(tmp_path, text)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert message in out.stderr, out.stderr


def test_bad_relief_diameter_fails_before_the_model_is_built() -> None:
    cfg = load_config(overrides={"modifications.sun.tip_relief_um": 20.0,
                                 "modifications.sun.tip_relief_diameter": 0.95})
    with pytest.raises(InputError, match="modifications.sun.tip_relief_diameter = 0.95"):
        build_system(cfg, "rm")
    with pytest.raises(InputError, match="modifications = given: the LPM"):
        build_system(load_config(overrides={"modifications.sun.helix_crowning_um": 5.0}),
                     "lpm")


# ------------------------------------------------------------------ the designed example

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "lead_corrected.toml"


def test_lead_corrected_example_is_valid() -> None:
    out = subprocess.run([sys.executable, "-m", "planetflex", "check", str(EXAMPLE)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    cfg = load_config(EXAMPLE)
    assert cfg.modifications.planet_sun_flank.helix_angle_modification_um < -100
    assert cfg.modifications.planet_ring_flank.helix_crowning_um > 0


@pytest.mark.slow
def test_lead_corrected_example_meets_its_target_on_the_default_rfcdm() -> None:
    """Issue 13: face_load_factor_sun_planet and _ring_planet (worst planet) <= 1.25 at T0,
    quasi-statically over a mesh cycle on the default RFCDM (the FE parts of the default
    stage; tuned by examples/tune_lead_corrected.py, 12 angles: 1.107 / 1.153)."""
    from planetflex.results.metrics import mean_face_load_factor

    over: dict[str, object] = {"solver.quasistatic_span": "mesh",
                               "solver.quasistatic_angles": 12}
    ds = run_quasistatic(load_config(EXAMPLE, overrides=over), "rfcdm")
    fl = mean_face_load_factor(ds)
    ks, kr = float(fl.sel(mesh="sun_planet").max()), float(fl.sel(mesh="ring_planet").max())
    assert ks <= 1.25 and kr <= 1.25, (ks, kr)
    base = mean_face_load_factor(run_quasistatic(load_config(overrides=over), "rfcdm"))
    assert float(base.max()) > 1.7                           # unmodified: 1.95 / 1.80
