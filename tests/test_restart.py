"""Restart files (issue 15): a run killed (SIGKILL), stopped (SIGTERM, as batch schedulers
and `timeout` send) or interrupted (SIGINT) after its second restart file and continued
with `planetflex resume` equals the uninterrupted run in every variable, exactly.

Reference: the uninterrupted run of the same input in the same environment (one BLAS
thread, the same step implementation). Exact equality can fail: before the restart points
were put at chunk boundaries, a restart taken after 4000 of 6666 steps left four variables
off (theta_c 5.6e-17 rad, carrier speed 8.9e-16 and sun speed 4.4e-15 rad/s, ring-hole
displacements 2.7e-20 m): the outputs of the chunk-sized products over the samples (a BLAS
kernel sums a chunk of 801 rows otherwise than one of 2048). Mutation: ``dtheta`` (the
previous step's end-force response of the carrier angle) left out of the restart file
makes 19 of the 26 variables differ (load torque by 1.3e-6 N m)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from planetflex.config import load_config
from planetflex.config.io import config_to_toml
from planetflex.errors import InputError
from planetflex.results import io
from planetflex.runs.driver import resume_dynamics, run_dynamics
from planetflex.runs.restart import CHECKPOINT, INPUT, read_checkpoint

#: 0.3 s of the rigid model sampled at every step: 10,000 steps, 4.9 chunks of 2048
#: samples, so a restart file (after every chunk: checkpoint_every below any wall time)
#: every 2048 steps; the reference step keeps the subprocesses from compiling the step kernel
OVER = {"solver.model": "rm", "output.every": 1, "solver.duration": 0.3,
        "output.save_every": 0.0, "output.checkpoint_every": 1e-9,
        "solver.step": "reference"}
#: the second restart file is written after this step (two chunks of samples)
SECOND = 2 * 2048 - 1


def _same(a: xr.Dataset, b: xr.Dataset) -> None:
    """Every variable and coordinate of ``a`` and ``b`` bit-for-bit equal."""
    assert sorted(a.data_vars) == sorted(b.data_vars)
    for name in list(a.data_vars) + list(a.coords):
        x, y = a[name].values, b[name].values
        assert x.shape == y.shape, name
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> xr.Dataset:
    out = tmp_path_factory.mktemp("full")
    run_dynamics(load_config(None, {**OVER, "output.checkpoint_every": 0.0}), out_dir=out)
    return io.read_dataset(out / "results.nc")


def _second_written(folder: Path) -> bool:
    try:
        return int(read_checkpoint(folder / CHECKPOINT, state=False).meta["step"]) >= SECOND
    except InputError:
        return False


def _start(folder: Path) -> subprocess.Popen[str]:
    folder.mkdir()
    cfg_file = folder.parent / f"{folder.name}.toml"
    cfg_file.write_text(config_to_toml(load_config(None, OVER)))
    return subprocess.Popen([sys.executable, "-m", "planetflex", "run", str(cfg_file), "--out",
                             str(folder), "--no-plots", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def stopped(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, int, str]]:
    """Three runs started together, each sent its signal once its second restart file
    is there: (folder, exit code, stderr) per signal."""
    base = tmp_path_factory.mktemp("stopped")
    runs = {sig: (base / sig.name, _start(base / sig.name))
            for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)}
    sent: set[signal.Signals] = set()
    deadline = time.monotonic() + 900
    while len(sent) < len(runs) and time.monotonic() < deadline:
        for sig, (folder, proc) in runs.items():
            if sig not in sent and (_second_written(folder) or proc.poll() is not None):
                proc.send_signal(sig)
                sent.add(sig)
        time.sleep(0.02)
    out = {}
    for sig, (folder, proc) in runs.items():
        _, err = proc.communicate(timeout=600)
        out[sig.name] = (folder, proc.returncode, err)
    return out


@pytest.mark.parametrize("name, code", [("SIGKILL", -9), ("SIGTERM", 143), ("SIGINT", 130)])
def test_stopped_run_resumes_to_the_uninterrupted_result(
        stopped: dict[str, tuple[Path, int, str]], uninterrupted: xr.Dataset, name: str,
        code: int) -> None:
    folder, rc, err = stopped[name]
    assert rc == code, err                         # (not finished before the signal)
    meta = read_checkpoint(folder / CHECKPOINT, state=False).meta
    assert meta["step"] >= SECOND and not meta.get("complete")
    if name != "SIGKILL":                          # stopped at a step boundary, said so
        assert f"stopped by {name}" in err and "planetflex resume" in err
    if name == "SIGKILL":                          # the command (in this process)
        from typer.testing import CliRunner

        from planetflex.cli import app

        res = CliRunner().invoke(app, ["resume", str(folder), "--no-plots", "--json"])
        assert res.exit_code == 0, res.output
        assert '"status": "completed"' in res.output
    else:
        resume_dynamics(folder)
    _same(io.read_dataset(folder / "results.nc"), uninterrupted)
    assert not (folder / "results.partial").exists()


def test_resume_refuses_a_changed_input_or_version(tmp_path: Path) -> None:
    out = tmp_path / "r"
    run_dynamics(load_config(None, {**OVER, "solver.duration": 0.07}), out_dir=out)
    assert read_checkpoint(out / CHECKPOINT, state=False).meta["complete"] is True
    with pytest.raises(InputError, match="the run is complete"):
        resume_dynamics(out)
    text = (out / INPUT).read_text()
    (out / INPUT).write_text(text.replace("duration = 0.07", "duration = 0.08"))
    with pytest.raises(InputError, match="differs from the input the run was started with"):
        resume_dynamics(out, duration=0.1)
    (out / INPUT).write_text(text)
    import planetflex.runs.restart as restart

    old = restart.__version__
    restart.__version__ = "0.0.0-other"
    try:
        with pytest.raises(InputError, match="written by planetflex"):
            resume_dynamics(out, duration=0.1)
    finally:
        restart.__version__ = old


def test_a_finished_run_is_extended(tmp_path: Path) -> None:
    """``resume --duration`` continues a finished run: its samples equal the longer
    uninterrupted run's (to round-off: the old end is a chunk boundary of the extended
    run only; measured max relative difference 0 to 4e-15)."""
    cfg = {**OVER, "solver.duration": 0.07}
    short, longer = tmp_path / "short", tmp_path / "long"
    run_dynamics(load_config(None, cfg), out_dir=short)
    resume_dynamics(short, duration=0.1)
    run_dynamics(load_config(None, {**cfg, "solver.duration": 0.1}), out_dir=longer)
    a, b = io.read_dataset(short / "results.nc"), io.read_dataset(longer / "results.nc")
    np.testing.assert_array_equal(a.time.values, b.time.values)
    for name in ("mesh_load", "theta_c", "carrier_speed", "slice_force"):
        x, y = a[name].values, b[name].values
        assert float(np.max(np.abs(x - y))) <= 1e-13 * float(np.max(np.abs(y))), name


def test_no_restart_file_is_one_line(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "planetflex", "resume", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "restart file" in res.stderr
    assert os.listdir(tmp_path) == []


def test_a_full_disk_keeps_the_previous_restart_file(
        tmp_path: Path, uninterrupted: xr.Dataset, monkeypatch: pytest.MonkeyPatch) -> None:
    """An injected ENOSPC while the second restart file is written: the run stops with one
    line naming the file and saying the previous one is intact; resumed from that one (a
    chunk file written after it is dropped), the result is the uninterrupted run's."""
    from planetflex import atomic
    from planetflex.errors import OutputError
    from test_outputs_locked import _FullDisk

    real = atomic._open_temporary
    writes = {"n": 0}

    def opener(path: Path) -> object:
        if CHECKPOINT in path.name:
            writes["n"] += 1
            if writes["n"] == 2:
                return _FullDisk(path, 0)      # every write fails with ENOSPC
        return real(path)

    monkeypatch.setattr(atomic, "_open_temporary", opener)
    out = tmp_path / "full-disk"
    with pytest.raises(OutputError) as info:
        run_dynamics(load_config(None, OVER), out_dir=out)
    msg = str(info.value)
    assert CHECKPOINT in msg and "no space left on device" in msg and "intact" in msg
    assert "\n" not in msg
    monkeypatch.undo()
    meta = read_checkpoint(out / CHECKPOINT, state=False).meta
    assert meta["step"] == 2047 and len(list((out / "results.partial").glob("*.nc"))) == 2
    resume_dynamics(out)
    _same(io.read_dataset(out / "results.nc"), uninterrupted)
