"""The run and quasistatic commands end to end: files, JSON, errors."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from cli_inprocess import cli as _cli
from planetflex.config import load_config


def test_run_writes_results(tmp_path: Path) -> None:
    out = tmp_path / "r"
    res = _cli("run", "--model", "rm", "--duration", "0.01", "--out", str(out), "--json",
               "--no-plots")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["status"] == "completed" and data["model"] == "rm"
    assert data["max_residual"] <= 1e-8
    assert isinstance(data.get("warnings", []), list)       # one string per warning
    ds = xr.open_dataset(out / "results.nc")
    # K_gamma (Eq. 36) = Np max_i F_i / sum_i F_i recomputed from the slice forces, over the
    # samples whose mean mesh load is >= 5 % of its peak (the basis the summary names);
    # measured: equal to 1e-15 (1.00718 sun-planet, 1.00895 ring-planet)
    assert data["kgamma_basis"] == "samples whose mean mesh load is at least 5% of its peak"
    planet_force = ds.slice_force.sum(["slot", "slice"])
    for m in ("sun_planet", "ring_planet"):
        f = planet_force.sel(mesh=m).values                  # (time, planet)
        mean = f.mean(axis=1)
        kg = f.shape[1] * f.max(axis=1) / f.sum(axis=1)
        expected = kg[mean >= 0.05 * mean.max()].max()
        assert abs(data[f"kgamma_{m.split('_')[0]}_max"] / expected - 1) < 1e-12
    assert data["kgamma_max"] == max(data["kgamma_sun_max"], data["kgamma_ring_max"])
    for dim in ("time", "planet", "mesh", "slot", "slice", "ring_tooth", "hole"):
        assert dim in ds.dims
    assert ds.slice_force.attrs["units"] == "N"
    # the input travels with the results and reads back to the same configuration
    cfg = load_config()
    back = tomllib.loads(ds.attrs["config_toml"])
    assert back["gears"]["ring"]["teeth"] == 93
    assert ds.attrs["model"] == "rm" and ds.attrs["status"] == "completed"
    assert cfg.title == ds.attrs["title"]
    assert not (out / "results.partial").exists()


def _kgamma_max(planet_force: np.ndarray) -> float:
    """max over samples of Eq. 36, Np max_i F_i / sum_i F_i, from (sample, planet) forces."""
    return float(np.max(planet_force.shape[1] * planet_force.max(axis=1)
                        / planet_force.sum(axis=1)))


def test_quasistatic_json(tmp_path: Path) -> None:
    res = _cli("quasistatic", "--model", "rm", "--angles", "5", "--json",
               "--out", str(tmp_path / "qs"))
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    # K_gamma recomputed from the written slice forces over every angle (quasi-static: all
    # loaded); measured equal to 2e-16 (1.00577 on both meshes)
    ds = xr.open_dataset(tmp_path / "qs" / "results.nc")
    planet_force = ds.slice_force.sum(["slot", "slice"])
    for m in ("sun_planet", "ring_planet"):
        f = planet_force.sel(mesh=m).values                  # (angle, planet)
        expected = _kgamma_max(f)
        assert abs(data[f"kgamma_{m.split('_')[0]}_max"] / expected - 1) < 1e-12
        # the 5 angles are 2 pi / Np apart: an equally spaced, error-free stage repeats
        # itself with the planets renumbered by one (Parker & Lin 2004 phasing; assembly
        # condition (zs + zr) / Np integer); measured to 1.9e-12 of the largest load with the
        # one-factorisation sweep of issue 11 (9e-15 with the reference solve per angle)
        assert np.abs(f[1:] - np.roll(f[:-1], -1, axis=1)).max() <= 1e-11 * f.max()
    assert set(data["mesh_load_mean"]) == {"sun_planet", "ring_planet"}
    # mean mesh load = sun torque / (Np r_bs cos beta_b) (torque balance, exact per angle)
    import math

    from planetflex.gears.geometry import stage_geometry
    geo = stage_geometry(load_config().gears)
    fbar = 4e6 * 32 / 125 / (5 * geo.sun.base_radius * math.cos(geo.sun.base_helix_angle))
    assert abs(data["mesh_load_mean"]["sun_planet"] / fbar - 1) < 1e-9
    # the stages of the command, itemised (issue 11)
    assert set(data["timings"]) == {"imports", "build", "solve", "results", "summary", "write"}


def test_run_refuses_unresolved_dt(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[solver]\ndt = 0.005\n")
    res = _cli("run", str(cfg), "--model", "rm", "--duration", "0.05", "--out",
               str(tmp_path / "x"), "--json")
    assert res.returncode == 2
    assert res.stderr.startswith("planetflex: error: solver.dt = 0.005: too large")
    assert "Traceback" not in res.stderr


def test_bad_options() -> None:
    res = _cli("run", "--model", "rm", "--duration", "-1", "--json")
    assert res.returncode == 2 and "--duration = -1.0: must be > 0" in res.stderr
    res = _cli("run", "--model", "xyz", "--duration", "0.01", "--json")
    assert res.returncode == 2 and "--model = xyz" in res.stderr


def test_summary_skips_the_start_up() -> None:
    """K_gamma in the run summary: after solver.settle_time only (Np max F / sum F of the
    settled loads, Eq. 36, computed here from the mesh loads); the start-up maximum apart."""
    import numpy as np

    from planetflex.results.metrics import run_summary as summary
    from synthetic_results import make_dataset

    ds = make_dataset(n=400, dt=1e-3)                     # 0.4 s, five planets
    load = ds.mesh_load.values.copy()
    t = ds.time.values
    load[t < 0.1, 0, :] *= 1.5                            # a start-up wave on planet 1
    ds["mesh_load"] = (ds.mesh_load.dims, load, ds.mesh_load.attrs)
    kg = 5 * load.max(axis=1) / load.sum(axis=1)          # (time, mesh)
    ds["load_sharing"] = (ds.load_sharing.dims, kg, ds.load_sharing.attrs)
    ds.attrs["settle_time"] = 0.1
    s = summary(ds)
    late = t >= 0.1
    assert abs(s["kgamma_ring_max"] - kg[late, 1].max()) < 1e-12
    assert abs(s["kgamma_max"] - kg[late].max()) < 1e-12
    assert abs(s["kgamma_max_startup"] - kg[~late].max()) < 1e-12
    assert s["kgamma_max_startup"] > 1.3 > s["kgamma_max"]
    assert abs(s["mesh_load_mean_sun"] - load[late, :, 0].mean()) < 1e-6
    tooth = ds.tooth_load.sel(mesh="ring_planet").values
    assert s["peak_tooth_load_ring"] == float(tooth[late].max())     # over the window only
    assert "settle_time" in s["kgamma_basis"]
    assert s["face_load_factor_ring"] >= 1.0             # peak / mean line load
    ds.attrs["settle_time"] = 1.0                         # longer than the run: all samples
    s = summary(ds)
    assert abs(s["kgamma_max"] - np.nanmax(kg)) < 1e-12
    assert "shorter" in s["kgamma_basis"]


def test_ctrl_c_exit_code_and_message(monkeypatch, capsys, tmp_path: Path) -> None:
    """Ctrl-C during `run`: exit code 130 and one line naming where the samples are."""
    import planetflex.runs.driver as driver
    from planetflex.cli import main
    from planetflex.solve.integrator import IntegrationInterrupted

    def interrupted(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise IntegrationInterrupted("step 7 (t = 0.0002 s): interrupted by the user; the "
                                     "samples so far are in X/results.nc", None, None, None)

    monkeypatch.setattr(driver, "run_dynamics", interrupted)
    code = main(["run", "--model", "rm", "--out", str(tmp_path), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 130
    assert "planetflex: step 7 (t = 0.0002 s): interrupted by the user" in err
