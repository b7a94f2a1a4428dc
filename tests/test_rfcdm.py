"""The rigid-flexible coupling model at rated torque (issue 5; paper Figs. 17 and 24), on a
coarse FE mesh so that CI builds both parts in well under a minute: the ring's quasi-static
deformed shape has a circumferential order-Np (pentagram) component, and the radial response
of a ring tooth over a carrier revolution has its dominant order at Np per revolution."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from planetflex.config import load_config
from planetflex.runs.driver import build_model, run_quasistatic

COARSE = {"fe.ring.mesh.size": 0.25, "fe.ring.mesh.seat_size": 0.06,
          "fe.carrier.mesh.size": 0.2, "fe.carrier.mesh.seat_size": 0.1,
          "gears.stiffness.slices": 10}


@pytest.fixture(scope="module")
def qs() -> xr.Dataset:
    cfg = load_config(overrides={**COARSE, "solver.quasistatic_angles": 20})
    return run_quasistatic(cfg, "rfcdm")


def _radial(ds: xr.Dataset) -> np.ndarray:
    zr = ds.sizes["ring_tooth"]
    phi = 2 * math.pi * np.arange(zr) / zr
    u = ds.ring_tooth_displacement.values                       # (n, zr, 3)
    return u[..., 0] * np.cos(phi) + u[..., 1] * np.sin(phi)


def test_ring_deforms_as_a_pentagram(qs: xr.Dataset) -> None:
    ur = _radial(qs)[0]                                          # theta_c = 0
    amp = np.abs(np.fft.rfft(ur - ur.mean())) / ur.size
    order = 1 + int(np.argmax(amp[1:12]))
    assert order == 5                                            # Np = 5
    assert amp[5] > 3 * np.delete(amp[1:12], 4).max()


def test_ring_tooth_radial_response_order_np(qs: xr.Dataset) -> None:
    ur = _radial(qs)[:, 0]                                       # tooth 1 over a revolution
    amp = np.abs(np.fft.rfft(ur - ur.mean())) / ur.size
    assert 1 + int(np.argmax(amp[1:10])) == 5


def test_rfcdm_torque_balance_and_sharing(qs: xr.Dataset) -> None:
    from planetflex.gears.geometry import stage_geometry
    geo = stage_geometry(load_config().gears)
    geo_rb_sun = geo.sun.base_radius * math.cos(geo.sun.base_helix_angle)
    sun = qs.mesh_load.sel(mesh="sun_planet").sum("planet").values * geo_rb_sun
    np.testing.assert_allclose(sun, 4e6 * 32 / 125, rtol=1e-9)
    # K_gamma (Eq. 36) of the planets' ring-mesh loads; 20 angles over a revolution, so angles
    # 4 apart are 2 pi / Np apart: the stage repeats itself with the planets renumbered, up
    # to the coarse FE ring's lack of cyclic symmetry (measured 1.6e-3 of the largest load,
    # K_gamma 1.0007-1.0028)
    f = qs.mesh_load.sel(mesh="ring_planet").values
    np.testing.assert_allclose(qs.load_sharing.sel(mesh="ring_planet").values,
                               f.shape[1] * f.max(axis=1) / f.sum(axis=1), rtol=1e-12)
    assert np.abs(f[4:] - np.roll(f[:-4], -1, axis=1)).max() <= 4e-3 * f.max()


def test_rfcdm_free_rotation() -> None:
    system = build_model(load_config(overrides=COARSE), "rfcdm")
    K = system.K
    assert np.max(np.abs(K[:, system.theta_index])) <= 1e-12 * np.max(np.abs(K))
    assert system.n > 500


def _coast_start(dt: float, mesh: dict[str, object]) -> xr.Dataset:
    from planetflex.runs.driver import run_dynamics

    cfg = load_config(overrides={
        **mesh, "solver.coast_flanks": True, "solver.dt": dt, "solver.start": "rest",
        "output.every": int(round(3e-5 / dt)),
        **{f"gears.{g}.tooth_thickness_allowance": 5e-6 for g in ("sun", "planet", "ring")}})
    return run_dynamics(cfg, "rfcdm", duration=0.006)


@pytest.fixture(scope="module")
def coast_rattle() -> xr.Dataset:
    """Both flanks, 5 um allowances, from rest on the coarse mesh, dt = 3e-5 s."""
    return _coast_start(3e-5, COARSE)


def test_coast_flank_rattle_runs(coast_rattle: xr.Dataset) -> None:
    """Both flanks, 5 um allowances (9.4 um backlash), from rest: the start-up rattles the
    planets between drive and coast flanks; the active-set iteration settles every step (it
    cycled at a slice whose pinning force had been promoted, before the once-per-step rule)
    and the coast flanks carry load, never tension."""
    ds = coast_rattle
    assert ds.attrs["status"] == "completed" and ds.attrs["max_residual"] <= 1e-8
    assert float(ds.coast_slice_force.max()) > 0.0
    assert float(ds.coast_slice_force.min()) >= 0.0 and float(ds.slice_force.min()) >= 0.0


def test_coast_flank_impacts_converge_with_dt_on_the_coarse_mesh(coast_rattle: xr.Dataset
                                                                  ) -> None:
    """The only guard in make test against held-slice force spikes (issue 12): the same
    start on the coarse CI mesh, the peak coast slice force the same at dt = 3e-5 s and
    1e-5 s (the same sampled instants). Measured 64.96 / 64.93 kN (4.6e-4 apart). With the
    upper limit of a held slice's force removed (``contact.PROMOTE_ABOVE = inf``) the
    3e-5 s run takes 2324 kN for a step (1e-5 s: 64.9 kN), as the default mesh did."""
    peaks = [float(ds.coast_slice_force.max())
             for ds in (coast_rattle, _coast_start(1e-5, COARSE))]
    assert peaks[0] > 0.0 and peaks[0] == pytest.approx(peaks[1], rel=2e-3)   # measured 4.6e-4


@pytest.mark.slow  # make test-all: a cold FE cache builds the default ring and carrier
def test_coast_flank_impacts_converge_with_dt() -> None:
    """The same on the default FE mesh: the peak coast slice force is the same at
    dt = 3e-5 s and 1e-5 s (measured 54.0 / 54.0 kN). Held slices whose pinning force far
    exceeded c d' (the top of the contact law's completion at the jump) once took MN-size
    forces for a step here (3.2 MN at 3e-5 s)."""
    peaks = [float(_coast_start(dt, {"gears.stiffness.slices": 20}).coast_slice_force.max())
             for dt in (3e-5, 1e-5)]
    assert peaks[0] > 0.0 and peaks[0] == pytest.approx(peaks[1], rel=0.1)


def test_validate_fig17_fig24_rows(qs: xr.Dataset) -> None:
    """The validate rows of Figs. 17 and 24 on the same coarse sweep (issue 14): order Np
    dominant at every angle (measured >= 6.5 x the next order on the default meshes), lobes
    advancing 1 rad per rad of carrier (measured 1.0000), tooth 1's dominant order Np per
    revolution. Mutations: the ring mirrored (u_y -> -u_y: a pentagram turning against the
    carrier) gives slope -1 and 'differs: unexplained'; the teeth shuffled destroys the order
    (the shape row fails); Np = 4 asked fails both order rows."""
    from planetflex.validation import ringshape

    shape, turn = ringshape.shape_rows(qs, 5)
    assert shape.verdict == "agrees" and shape.value >= ringshape.DOMINANCE, shape
    assert turn.verdict == "agrees" and turn.value == pytest.approx(1.0, abs=0.05), turn
    assert ringshape.tooth_order_row(qs, 5).verdict == "agrees"
    mirrored = qs.copy()
    u = qs.ring_tooth_displacement.values.copy()
    u[..., 1] *= -1.0
    mirrored["ring_tooth_displacement"] = (qs.ring_tooth_displacement.dims, u)
    # the mirror also moves tooth j to -phi_j: renumber so that tooth j sits at phi_j again
    mirrored = mirrored.isel(ring_tooth=(-np.arange(u.shape[1])) % u.shape[1])
    bad = ringshape.shape_rows(mirrored, 5)[1]
    assert bad.verdict == "differs: unexplained" and bad.value == pytest.approx(-1.0, abs=0.05)
    shuffled = qs.isel(ring_tooth=np.random.default_rng(1).permutation(u.shape[1]))
    assert ringshape.shape_rows(shuffled, 5)[0].verdict == "differs: unexplained"
    assert ringshape.shape_rows(qs, 4)[0].verdict == "differs: unexplained"
    assert ringshape.tooth_order_row(qs, 4).verdict == "differs: unexplained"
