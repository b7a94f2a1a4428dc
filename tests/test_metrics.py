"""Results metrics against closed forms on synthetic signals (planetflex.results.metrics)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from planetflex.results import metrics as M
from synthetic_results import make_dataset

# 1000 samples at 1 kHz with f_m = zr f_c = 20 Hz exactly: every signal spans whole cycles
OMEGA = 2.0 * math.pi * 20.0 / 93.0


@pytest.fixture(scope="module")
def ds() -> xr.Dataset:
    return make_dataset(n=1000, dt=1e-3, omega=OMEGA)


def _with_loads(ds: xr.Dataset, loads: list[float]) -> xr.Dataset:
    f = np.broadcast_to(np.asarray(loads, float)[None, :, None], ds["mesh_load"].shape).copy()
    return ds.assign(mesh_load=(ds["mesh_load"].dims, f))


# ------------------------------------------------------------------- Eq. 36

def test_load_sharing_equal_loads_is_one(ds):
    kg = M.load_sharing(_with_loads(ds, [3e5] * 5))
    assert kg.dims == ("time",)
    np.testing.assert_allclose(kg.values, 1.0, rtol=0, atol=1e-15)


def test_load_sharing_one_planet_twice_the_others(ds):
    # Eq. 36: 5 * 2 / (2 + 1 + 1 + 1 + 1) = 10/6
    kg = M.load_sharing(_with_loads(ds, [2.0, 1.0, 1.0, 1.0, 1.0]), mesh=None)
    assert set(kg.dims) == {"time", "mesh"}
    np.testing.assert_allclose(kg.values, 10.0 / 6.0, rtol=1e-15)


def test_load_sharing_zero_load_is_nan():
    assert np.isnan(M.load_sharing_coefficient(np.zeros(5)))


def test_load_sharing_of_equally_phased_ripple(ds):
    # F_i = F (1 + r sin(phi + 2 pi k_i / 5)), k_i a permutation of 0..4: the sum is 5 F, so
    # K_gamma = 1 + r max_i sin(...), whose maximum over phi is 1 + r and whose mean over phi
    # is 1 + r sin(pi/5) / (pi/5). 50 samples per mesh cycle: sampling error ~ r (2 pi/50)^2.
    kg = M.load_sharing(ds)
    r = 0.1
    assert float(kg.max()) == pytest.approx(1 + r, abs=r * (2 * math.pi / 50) ** 2)
    assert float(kg.mean()) == pytest.approx(1 + r * math.sin(math.pi / 5) / (math.pi / 5),
                                             abs=r * (2 * math.pi / 50) ** 2)


# ------------------------------------------------------------------- Eq. 35

def test_sd_loads_split_in_stiffness_ratio_and_sum_to_mesh_load(ds):
    rng = np.random.default_rng(1)
    sf = rng.uniform(0.0, 1e5, ds["slice_force"].shape)       # any distribution over slices
    sk = np.zeros(ds["slice_stiffness"].shape)
    sk[..., 0, :] = 3.0e8                                     # pair 1: 3x the stiffness of 2
    sk[..., 1, :] = 1.0e8
    sk[:5, 0, 0, 1, :] = 0.0                                  # pair 2 out of contact: gets 0
    dims = ds["slice_force"].dims
    d2 = ds.assign(slice_force=(dims, sf), slice_stiffness=(dims, sk))
    sd = M.sd_tooth_loads(d2)
    assert sd.dims == ("time", "planet", "mesh", "slot")
    total = sf.sum(axis=(-1, -2))
    np.testing.assert_allclose(sd.sum("slot").values, total, rtol=1e-13)
    rest = np.ones(sd.shape[:-1], bool)
    rest[:5, 0, 0] = False
    np.testing.assert_allclose(sd.values[..., 0][rest], 0.75 * total[rest], rtol=1e-13)
    np.testing.assert_allclose(sd.values[..., 1][rest], 0.25 * total[rest], rtol=1e-13)
    np.testing.assert_allclose(sd.values[:5, 0, 0, 0], total[:5, 0, 0], rtol=1e-13)
    assert np.all(sd.values[:5, 0, 0, 1] == 0.0)


def test_sd_loads_without_stiffness_are_zero():
    out = M.stiffness_split(np.zeros((3, 2)), np.ones(3))
    assert np.all(out == 0.0)


# ------------------------------------------------------------------- Eq. 37

def test_u_eq_of_circular_motion_is_constant(ds):
    # sun: (A sin, A cos, A/2) -> u_eq = A sqrt(1.25) at every sample
    u = M.u_eq(ds["sun_displacement"])
    np.testing.assert_allclose(u.values, 1e-5 * math.sqrt(1.25), rtol=1e-13)


def test_u_eq_of_planet_in_its_frame(ds):
    # planet i: (radial, tangential, axial) = (1, 2, 3) A sin(phi_i) -> u_eq = sqrt(14) A |sin|
    pd = ds["planet_displacement"]
    expect = math.sqrt(14.0) * np.abs(pd.sel(planet_axis="radial").values)
    np.testing.assert_allclose(M.u_eq(pd).values, expect, rtol=1e-13, atol=1e-22)
    # the same motion written in a frame turned by 0.7 rad about z has the same norm
    a = 0.7
    rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    g = xr.DataArray(np.einsum("ij,tpj->tpi", rot, pd.values), dims=("time", "planet", "axis"))
    np.testing.assert_allclose(M.u_eq(g).values, expect, rtol=1e-13, atol=1e-22)


def test_rms_of_a_sine_is_amplitude_over_root_two():
    t = np.arange(1000) * 1e-3
    A = 3.0
    da = xr.DataArray(2.0 + A * np.sin(2 * math.pi * 10 * t), dims=("time",),
                      coords={"time": t}, name="x")
    assert float(M.rms(da, remove_mean=True)) == pytest.approx(A / math.sqrt(2), rel=1e-12)
    # with the offset: sqrt(c^2 + A^2/2)
    assert float(M.rms(da)) == pytest.approx(math.sqrt(4 + A * A / 2), rel=1e-12)
    # a window of 3 whole periods (300 samples of a 10 Hz sine), mean removed in the window
    w = M.rms(da, window=(0.1, 0.3995), remove_mean=True)
    assert float(w) == pytest.approx(A / math.sqrt(2), rel=1e-12)


def test_rms_vibration_values(ds):
    r = M.rms_vibration(ds)
    assert float(r["sun_rms"]) == pytest.approx(1e-5 * math.sqrt(1.25), rel=1e-12)
    # planet: components (1, 2, 3) A sin(...) -> RMS = A sqrt(14/2)
    np.testing.assert_allclose(r["planet_rms"].values, 1e-5 * math.sqrt(7.0), rtol=1e-12)
    # ring tooth: (A cos, A sin, 0.1 A) -> A sqrt(1.01)
    np.testing.assert_allclose(r["ring_tooth_rms"].values, 1e-5 * math.sqrt(1.01), rtol=1e-12)
    np.testing.assert_allclose(r["ring_hole_rms"].values, 0.5e-5, rtol=1e-12)


def test_window_outside_record_is_an_error(ds):
    with pytest.raises(ValueError, match="no time samples"):
        M.select_window(ds, (5.0, 6.0))


# ------------------------------------------------------------------- spectra

@pytest.mark.parametrize("taper", ["hann", "none"])
def test_spectrum_peak_at_generating_frequency_and_amplitude(taper):
    n, dt = 2000, 5e-4
    t = np.arange(n) * dt
    f0, A = 50.0, 2.5                                  # 50 Hz = bin 50 of a 1 s record
    f, a = M.amplitude_spectrum(1.0 + A * np.sin(2 * math.pi * f0 * t + 0.3), dt, taper=taper,
                                remove_mean=True)
    k = int(np.argmax(a))
    assert f[k] == pytest.approx(f0, rel=1e-12)
    assert a[k] == pytest.approx(A, rel=1e-12)
    assert a[0] == pytest.approx(0.0, abs=1e-12)


def test_spectrum_keeps_the_mean_when_asked():
    x = 4.0 + np.sin(2 * math.pi * 5 * np.arange(100) / 100)
    f, a = M.amplitude_spectrum(x, 0.01, taper="none")
    assert a[0] == pytest.approx(4.0, rel=1e-12)
    assert a[5] == pytest.approx(1.0, rel=1e-12)


def test_mesh_load_spectrum_peaks_at_mesh_frequency(ds):
    # f_m = zr f_c = 93 * OMEGA / (2 pi) = 20 Hz; the mesh load ripple is 0.1 * 6e5 N
    sp = M.spectrum(ds, "mesh_load", planet=3, mesh="ring_planet")
    assert sp.attrs["mesh_frequency"] == pytest.approx(20.0, rel=1e-9)
    k = int(np.argmax(sp.values))
    assert float(sp["frequency"][k]) == pytest.approx(20.0, rel=1e-12)
    assert float(sp[k]) == pytest.approx(6.0e4, rel=1e-9)


def test_angle_spectrum_in_orders():
    qs = make_dataset(n=720, sample_dim="angle")
    sp = M.spectrum(qs, "mesh_load", planet=1, mesh="sun_planet")
    assert sp.attrs["frequency_units"] == "1/rev"
    assert sp.attrs["mesh_frequency"] == 93.0
    k = int(np.argmax(sp.values))
    assert float(sp["frequency"][k]) == pytest.approx(93.0, rel=1e-12)
    assert float(sp[k]) == pytest.approx(6.0e4, rel=1e-9)


def test_carrier_speed_from_theta_when_missing(ds):
    d2 = ds.drop_vars("carrier_speed")
    # theta_c = OMEGA t exactly -> f_m = 20 Hz
    assert M.mesh_frequency(d2) == pytest.approx(20.0, rel=1e-12)


# ------------------------------------------------------------------- KHbeta

def _slices(ds: xr.Dataset, per_slice: np.ndarray) -> xr.Dataset:
    sf = np.zeros(ds["slice_force"].shape)
    sf[..., 0, :] = per_slice
    return ds.assign(slice_force=(ds["slice_force"].dims, sf))


def test_khbeta_uniform_load_is_one():
    d = make_dataset(n=4, slices=10)
    k = M.khbeta(_slices(d, np.full(10, 1e4)))
    np.testing.assert_allclose(k.values, 1.0, rtol=1e-14)
    # the same total split over two pairs, still uniform along the face
    sf = np.full(d["slice_force"].shape, 5e3)
    np.testing.assert_allclose(M.khbeta(d.assign(slice_force=(d["slice_force"].dims, sf))).values,
                               1.0, rtol=1e-14)


def test_khbeta_linear_load_zero_to_two_w_is_two():
    # line load rising linearly from 0 at one face to 2w at the other: peak 2w, mean w
    d = make_dataset(n=3, slices=11)
    k = M.khbeta(_slices(d, np.linspace(0.0, 2.0, 11) * 1e4))
    np.testing.assert_allclose(k.values, 2.0, rtol=1e-14)


@pytest.mark.parametrize("nk", [4, 8, 16])
def test_khbeta_linear_load_at_slice_centres(nk):
    # w(z) = 2 w (z/B + 1/2) sampled at equal slice centres: peak 2w (1 - 1/(2 Nk)), mean w
    d = make_dataset(n=2, slices=nk)
    zc = d["slice_z"].values / 0.5 + 0.5
    k = M.khbeta(_slices(d, 2e4 * zc))
    np.testing.assert_allclose(k.values, 2.0 - 1.0 / nk, rtol=1e-13)


def test_mean_face_load_factor_sees_through_a_moving_contact_patch():
    """A load patch of two slices sweeping the face (a helical contact line) is uniform on
    average: KHbeta of the mean line load is 1 while every instantaneous KHbeta is Nk/2; a
    steady linear 0 -> 2w distribution stays 2 (as the instantaneous factor)."""
    nk = 10
    d = make_dataset(n=5 * nk, slices=nk)
    sf = np.zeros(d["slice_force"].shape)                 # (time, planet, mesh, slot, slice)
    for i in range(sf.shape[0]):
        k = (2 * i) % nk
        sf[i, ..., 0, k:k + 2] = 1e4
    moving = d.assign(slice_force=(d["slice_force"].dims, sf))
    np.testing.assert_allclose(M.khbeta(moving).values, nk / 2, rtol=1e-13)
    np.testing.assert_allclose(M.mean_face_load_factor(moving).values, 1.0, rtol=1e-13)
    steady = _slices(make_dataset(n=3, slices=11), np.linspace(0.0, 2.0, 11) * 1e4)
    np.testing.assert_allclose(M.mean_face_load_factor(steady).values, 2.0, rtol=1e-13)
    assert M.mean_face_load_factor(steady).dims == ("planet", "mesh")


def test_slice_widths():
    # equal slices of a 0.5 m face: 0.5 / Nk each
    np.testing.assert_allclose(M.slice_widths(make_dataset(n=2, slices=8)["slice_z"].values),
                               0.5 / 8, rtol=1e-14)
    # unequal centres: cells between midpoints, end cells mirrored -> edges -0.5, 0.5, 2, 4
    np.testing.assert_allclose(M.slice_widths([0.0, 1.0, 3.0]), [1.0, 1.5, 2.0], rtol=1e-14)


# ------------------------------------------------------------------- KV

def test_kv_constant_static_load():
    qs = make_dataset(n=360, sample_dim="angle", ripple=0.0)          # F_qs = 6e5 N
    dyn = make_dataset(n=1000, dt=1e-3, omega=OMEGA, ripple=0.25)       # F = 6e5 (1 + 0.25 s)
    kv = M.kv(dyn, qs)
    assert kv.dims == ("planet", "mesh")
    # peak of 1 + 0.25 sin at 50 samples per cycle: within 0.25 (1 - cos(pi/50))
    np.testing.assert_allclose(kv.values, 1.25, atol=0.25 * (1 - math.cos(math.pi / 50)))


def test_kv_series_follows_the_carrier_angle():
    # F_qs(theta) has a mesh-order ripple; F_dyn(t) = F_qs(theta_c(t)) (1 + a sin(2 pi 3 t)),
    # with theta_c(t) on the quasi-static angles, so KV(t) = 1 + a sin(2 pi 3 t) exactly
    qs = make_dataset(n=372, sample_dim="angle", ripple=0.1)
    th = qs["theta_c"].values
    n = 800
    idx = (np.arange(n) * 7) % th.size
    t = np.arange(n) * 1e-3
    theta = th[idx] + 2 * math.pi * (np.arange(n) * 7 // th.size)
    a = 0.2
    f = qs["mesh_load"].values[idx] * (1 + a * np.sin(2 * math.pi * 3 * t))[:, None, None]
    dyn = xr.Dataset({"theta_c": (("time",), theta),
                      "mesh_load": (("time", "planet", "mesh"), f)},
                     coords={"time": t, "planet": qs["planet"], "mesh": qs["mesh"]})
    k = M.kv_series(dyn, qs)
    np.testing.assert_allclose(k.values, (1 + a * np.sin(2 * math.pi * 3 * t))[:, None, None]
                               * np.ones((1, 5, 2)), rtol=1e-12)


def test_kv_series_needs_a_full_revolution():
    qs = make_dataset(n=100, sample_dim="angle").isel(angle=slice(0, 50))
    dyn = make_dataset(n=10)
    with pytest.raises(ValueError, match="full carrier revolution"):
        M.kv_series(dyn, qs)


# ------------------------------------------------------------------- TE

def test_transmission_error_statistics(ds):
    # TE = 1e-5 + 2e-6 sin(2 pi 20 t) over 20 whole cycles
    st = M.transmission_error_stats(ds)
    assert st.mean == pytest.approx(1e-5, rel=1e-12)
    assert st.rms_ac == pytest.approx(2e-6 / math.sqrt(2), rel=1e-12)
    # 50 samples per cycle: each sampled extreme is within 2e-6 (1 - cos(pi/50)) of +-2e-6
    assert st.peak_to_peak == pytest.approx(4e-6, abs=4e-6 * (1 - math.cos(math.pi / 50)))
    assert st.as_dict()["maximum"] == st.maximum


# ----------------------------------------------------------- separation events

def test_separation_events_from_flags():
    d = make_dataset(n=100, dt=1e-3, separate_at=(10, 19))
    ev = M.separation_events(d)
    assert len(ev) == 1
    e = ev[0]
    assert (e.planet, e.mesh, e.samples) == (1, "ring_planet", 10)
    assert e.start == pytest.approx(0.010) and e.end == pytest.approx(0.019)


def test_separation_events_from_slices_and_several_runs():
    d = make_dataset(n=60, dt=1e-3, separate_at=(5, 9))
    sf = d["slice_force"].values.copy()
    sf[30:33, 2, 0, 0, 1] = 0.0                     # planet 3, sun mesh: a second event
    sf[59, 4, 1, 1, 3] = 0.0                        # runs to the end of the record
    d = d.assign(slice_force=(d["slice_force"].dims, sf)).drop_vars("separated")
    ev = [(e.planet, e.mesh, e.samples, round(e.start, 6)) for e in M.separation_events(d)]
    assert ev == [(1, "ring_planet", 5, 0.005), (3, "sun_planet", 3, 0.03),
                  (5, "ring_planet", 1, 0.059)]
    assert M.runs([1, 1, 0, 1]) == [(0, 1), (3, 3)]


# --------------------------------------------------------------- steady state

def test_steady_window_of_an_exponential_spin_up():
    # w(t) = W (1 - exp(-t/tau)): the range over [t, T] is W (exp(-t/tau) - exp(-T/tau)), so
    # the window starts at the first sample >= t* = -tau ln(tol (1 - e^{-T/tau}) + e^{-T/tau})
    tau, T, tol, W = 0.05, 1.0, 1e-3, 1.3
    t = np.linspace(0.0, T, 2001)
    d = xr.Dataset({"carrier_speed": (("time",), W * (1 - np.exp(-t / tau)))},
                   coords={"time": t})
    start, end = M.steady_window(d, rel_tol=tol)
    t_star = -tau * math.log(tol * (1 - math.exp(-T / tau)) + math.exp(-T / tau))
    assert start == t[np.searchsorted(t, t_star)]
    assert end == T
    assert M.steady_window(d, rel_tol=tol, min_length=0.8) is None


def test_steady_window_looks_through_ripple_and_before_a_change():
    t = np.arange(4000) * 5e-4                        # 2 s
    w = 1.3 * (1 + 0.01 * np.sin(2 * math.pi * 20 * t))     # 1 % ripple at 20 Hz
    w = np.where(t > 1.5, w * 0.9, w)                 # a speed drop after 1.5 s
    d = xr.Dataset({"carrier_speed": (("time",), w)}, coords={"time": t})
    raw = M.steady_window(d, rel_tol=1e-3)            # the raw 1 % ripple exceeds 1e-3:
    assert raw is None or raw[1] - raw[0] < 0.025      # at most a part of one ripple cycle
    # a 0.05 s moving average removes the 20 Hz ripple: steady from the start to 1.5 s
    s, e = M.steady_window(d, rel_tol=1e-3, before=1.5, average_over=0.05)
    assert s == pytest.approx(0.05 - 5e-4, abs=1e-9) and e == pytest.approx(1.5, abs=1e-9)


def test_steady_window_quasistatic_is_whole_record():
    qs = make_dataset(n=10, sample_dim="angle")
    a = qs["angle"].values
    assert M.steady_window(qs) == (a[0], a[-1])


# ------------------------------------------------------------------- summary

def test_summary_figures(ds):
    s = M.summary(ds)
    assert s["rms_ueq_sun"] == pytest.approx(1e-5 * math.sqrt(1.25), rel=1e-12)
    assert s["rms_ueq_planet1"] == pytest.approx(1e-5 * math.sqrt(7.0), rel=1e-12)
    assert s["rms_ueq_ring_hole1"] == pytest.approx(0.5e-5, rel=1e-12)
    assert s["kgamma_ring_max"] == pytest.approx(1.1, abs=0.1 * (2 * math.pi / 50) ** 2)
    assert s["khbeta_ring_max"] == pytest.approx(1.0, rel=1e-14)
    assert s["face_load_factor_ring"] == pytest.approx(1.0, rel=1e-14)   # uniform slices
    # peak tooth load: slot 1 carries 2/3 of the peak mesh load 6e5 (1 + 0.1 ...)
    assert s["peak_tooth_load_ring"] == pytest.approx(2 / 3 * s["peak_mesh_load_ring"], rel=1e-14)
    assert s["separation_events"] == 0.0
    part = M.summary(ds.drop_vars(["sun_displacement", "transmission_error"]))
    assert math.isnan(part["rms_ueq_sun"]) and math.isnan(part["te_peak_to_peak"])


def test_settled_window() -> None:
    """After the run's settle_time; None without a start-up, past the end, or quasi-static."""
    from planetflex.results.metrics import settled_window

    ds = make_dataset(n=400, dt=1e-3)
    ds.attrs["settle_time"] = 0.1
    assert settled_window(ds) == (0.1, float(ds.time[-1]))
    ds.attrs["settle_time"] = 1.0
    assert settled_window(ds) is None
    del ds.attrs["settle_time"]
    assert settled_window(ds) is None
    qs = make_dataset(n=40, sample_dim="angle")
    qs.attrs["settle_time"] = 0.1
    assert settled_window(qs) is None
