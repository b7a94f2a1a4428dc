"""Run and study figures render to PNG files from synthetic Datasets (no pixel comparisons)."""

from __future__ import annotations

import math

import pytest
import xarray as xr

from planetflex.plots import run_plots as R
from planetflex.plots import study_plots as S
from synthetic_results import make_dataset

PNG = b"\x89PNG\r\n\x1a\n"
MIN_BYTES = 8_000          # a blank 60-dpi figure of these sizes is ~3 kB


@pytest.fixture(scope="module")
def dyn() -> xr.Dataset:
    return make_dataset(n=300, dt=1e-3, omega=2 * math.pi * 20 / 93, separate_at=(10, 19))


@pytest.fixture(scope="module")
def qs() -> xr.Dataset:
    return make_dataset(n=120, sample_dim="angle")


def _ok(path):
    data = path.read_bytes()
    assert data[:8] == PNG
    assert len(data) > MIN_BYTES, f"{path.name}: only {len(data)} bytes"


def test_plot_all_time_record(tmp_path, dyn):
    paths = R.plot_all(dyn, tmp_path, dpi=60)
    names = {p.name for p in paths}
    assert names == {
        "carrier_speed.png", "engaged_teeth.png", "sun_displacement.png",
        "planet1_displacement.png", "ring_tooth1_displacement.png",
        "ring_hole1_displacement.png", "mesh_parameters_planet1.png",
        "tooth_loads_planet1.png", "load_sharing.png", "rms_displacements.png",
        "spectrum_ring_mesh_load_planet1.png", "spectrum_sun_mesh_load_planet1.png",
        "transmission_error.png"}
    for p in paths:
        _ok(p)


def test_plot_all_quasistatic_overlay_skips_the_speed(tmp_path, qs):
    other = qs.copy()
    other["mesh_load"] = qs["mesh_load"] * 1.01
    paths = R.plot_all({"RFCDM": qs, "RM": other}, tmp_path, planet=2, dpi=60)
    names = {p.name for p in paths}
    assert "carrier_speed.png" not in names
    assert {"mesh_parameters_planet2.png", "tooth_loads_planet2.png",
            "load_sharing.png"} <= names
    for p in paths:
        _ok(p)


def test_single_figures_with_options(tmp_path, dyn):
    _ok(R.plot_ring_tooth_displacement(dyn, tmp_path / "t17.png", tooth=17, dpi=60))
    _ok(R.plot_spectrum(dyn, tmp_path / "te.png", var="transmission_error", dpi=60))
    _ok(R.plot_rms({"a": dyn, "b": dyn}, tmp_path / "rms.png", window=(0.1, 0.2), dpi=60))
    # without sd_tooth_load the SD curves are computed from the slice stiffness (Eq. 35)
    _ok(R.plot_tooth_loads(dyn.drop_vars("sd_tooth_load"), tmp_path / "tl.png", dpi=60))


def test_missing_data_is_a_clear_error(tmp_path, dyn, qs):
    with pytest.raises(ValueError, match="needs a time record"):
        R.plot_carrier_speed(qs, tmp_path / "x.png")
    with pytest.raises(ValueError, match="has no tooth_load"):
        R.plot_tooth_loads(dyn.drop_vars("tooth_load"), tmp_path / "x.png")
    assert R.plot_all(dyn[["input_torque"]], tmp_path / "none") == []


def test_study_figures(tmp_path):
    cases = ["A0", "A1", "A2", "B1", "B2", "C1"]
    rows = {c: {"kgamma_ring_max": 1.05 + 0.01 * i, "rms_ueq_sun": 1e-5 * (1 + i),
                "rms_ueq_planet1": 2e-5, "rms_ueq_ring_tooth1": 3e-5,
                "rms_ueq_ring_hole1": 1e-5} for i, c in enumerate(cases)}
    names = list(rows["A0"])
    summary = xr.Dataset(
        {k: (("case",), [rows[c][k] for c in cases]) for k in names},
        coords={"case": cases, "group": ("case", [c[0] for c in cases]),
                "status": ("case", ["completed"] * 5 + ["failed"])})
    paths = S.plot_study(summary, tmp_path, dpi=60)
    assert {p.name for p in paths} == {"study_rms.png", "study_load_sharing.png"}
    for p in paths:
        _ok(p)


def test_tooth_loads_with_coast_flanks(tmp_path, dyn):
    """Coast-flank mesh loads (solver.coast_flanks) are drawn below zero."""
    coast = dyn.assign(coast_mesh_load=0.1 * dyn.mesh_load)
    _ok(R.plot_tooth_loads({"both flanks": coast, "drive only": dyn}, tmp_path / "c.png",
                           dpi=60))
