"""`planetflex plot`: saved runs overlaid, summaries side by side, one-line input errors."""

from __future__ import annotations

import json
from pathlib import Path

from cli_inprocess import cli as _cli
from planetflex.results.io import write_dataset
from synthetic_results import make_dataset


def _runs(tmp_path: Path) -> tuple[Path, Path]:
    a = make_dataset(mesh_load=6.0e5)
    a.attrs["model"] = "rfcdm"
    b = make_dataset(mesh_load=5.0e5, ripple=0.2)
    b.attrs["model"] = "rm"
    pa = write_dataset(a, tmp_path / "rfcdm" / "results.nc")
    pb = write_dataset(b, tmp_path / "rm" / "results.nc")
    return pa, pb


def test_plot_overlays_runs(tmp_path: Path) -> None:
    pa, pb = _runs(tmp_path)
    out = tmp_path / "cmp"
    res = _cli("plot", str(pa), str(pb.parent), "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert set(data["runs"]) == {"RFCDM", "RM"}
    # the summaries are those of each file: mean mesh load as built (6e5 and 5e5 N)
    assert abs(data["runs"]["RFCDM"]["mesh_load_mean_ring"] / 6.0e5 - 1) < 1e-2
    assert abs(data["runs"]["RM"]["mesh_load_mean_ring"] / 5.0e5 - 1) < 1e-2
    names = {Path(p).name for p in data["plots"]}
    assert {"carrier_speed.png", "load_sharing.png", "tooth_loads_planet1.png"} <= names
    import matplotlib.image as mpimg

    assert all(mpimg.imread(p).shape[0] > 100 for p in data["plots"])   # decodable pictures


def test_load_sharing_figure_plots_eq36_of_each_run(tmp_path: Path, monkeypatch) -> None:
    # the plotted K_gamma of each run is Np max_i F_i / sum_i F_i of its own mesh loads
    import numpy as np
    import xarray as xr

    from planetflex.plots import run_plots

    figs: list = []
    monkeypatch.setattr(run_plots, "_save", lambda fig, path, dpi: figs.append(fig) or path)
    pa, pb = _runs(tmp_path)
    runs = {"RFCDM": xr.open_dataset(pa), "RM": xr.open_dataset(pb)}
    run_plots.plot_load_sharing(runs, tmp_path / "ks.png")
    lines = figs[0].axes[0].lines
    for i, d in enumerate(runs.values()):
        for j, mesh in enumerate(("ring_planet", "sun_planet")):
            f = d.mesh_load.sel(mesh=mesh).transpose("time", "planet").values
            line = lines[2 * i + j]
            np.testing.assert_allclose(line.get_xdata(), d.time.values, rtol=1e-12)
            np.testing.assert_allclose(line.get_ydata(), f.shape[1] * f.max(1) / f.sum(1),
                                       rtol=1e-12)


def test_plot_labels_and_same_model(tmp_path: Path) -> None:
    pa, _ = _runs(tmp_path)
    res = _cli("plot", str(pa), str(pa), "--out", str(tmp_path / "x"), "--json",
               "--label", "before", "--label", "after")
    assert res.returncode == 0, res.stderr
    assert set(json.loads(res.stdout)["runs"]) == {"before", "after"}


def test_plot_bad_input(tmp_path: Path) -> None:
    pa, pb = _runs(tmp_path)
    res = _cli("plot", str(tmp_path / "nothing"), "--out", str(tmp_path / "x"))
    assert res.returncode == 2
    assert res.stderr.startswith("planetflex: error: RESULTS = ") and "Traceback" not in res.stderr
    res = _cli("plot", str(pa), str(pb), "--label", "one", "--out", str(tmp_path / "x"))
    assert res.returncode == 2 and "--label" in res.stderr
    res = _cli("plot", str(pa), "--planet", "9", "--out", str(tmp_path / "x"))
    assert res.returncode == 2 and "--planet = 9" in res.stderr
    qs = write_dataset(make_dataset(sample_dim="angle"), tmp_path / "qs" / "results.nc")
    res = _cli("plot", str(pa), str(qs), "--out", str(tmp_path / "x"))
    assert res.returncode == 2 and "mixes time-domain" in res.stderr
