"""The integrators' front door (``planetflex.solve.integrate``, issue 12) and the run layer's
pieces: the registry, ``integrate`` against the class it names, the frozen time-step check,
the partial-save class."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from planetflex.errors import InputError
from planetflex.solve.integrate import METHODS, create, integrate
from planetflex.solve.integrator import IntegrationResult, IntegratorSettings
from planetflex.solve.newmark import HHT, Newmark
from planetflex.solve.pim import PIM
from planetflex.solve.timestep import TimeStepCheck
from test_integrators_problems import pair_mesh, rolling_problem

SETTINGS = IntegratorSettings(dt=1e-4, output_every=5, step="reference", hht_alpha=-0.05)


def _problem():  # type: ignore[no-untyped-def]
    return rolling_problem(6, mesh=pair_mesh(7))


def test_registry_names_the_three_schemes() -> None:
    assert METHODS == {"pim": PIM, "newmark": Newmark, "hht": HHT}
    assert create(_problem(), "newmark", SETTINGS).scheme == "newmark"   # alpha dropped
    assert create(_problem(), "hht", SETTINGS).scheme == "hht"
    assert create(_problem(), "pim", SETTINGS).settings.hht_alpha == 0.0
    with pytest.raises(InputError, match="solver.integrator = rk4: must be one of pim, "
                                         "newmark, hht"):
        create(_problem(), "rk4", SETTINGS, key="solver.integrator")


@pytest.mark.parametrize("method", ["pim", "newmark", "hht"])
def test_integrate_is_the_class_run(method: str) -> None:
    # the front door returns the IntegrationResult of the class's own run, bit for bit
    res = integrate(_problem(), (0.0, 0.01), method, settings=SETTINGS)
    alpha = SETTINGS.hht_alpha if method == "hht" else 0.0
    own = METHODS[method](_problem(), dataclasses.replace(SETTINGS, hht_alpha=alpha))
    ref = own.run(0.01)
    assert isinstance(res, IntegrationResult) and res.status == 0
    assert res.t.size == ref.t.size > 10
    np.testing.assert_array_equal(res.q, ref.q)
    np.testing.assert_array_equal(res.slice_force, ref.slice_force)
    # options replace settings fields, as they would on the class
    fine = integrate(_problem(), (0.0, 0.01), method, settings=SETTINGS, output_every=1)
    assert fine.t.size == 5 * (ref.t.size - 1) + 1


def test_newmark_and_hht_differ() -> None:
    # the registry's "hht" really applies alpha (a wrong map to Newmark would pass the above)
    a = integrate(_problem(), (0.0, 0.01), "newmark", settings=SETTINGS)
    b = integrate(_problem(), (0.0, 0.01), "hht", settings=SETTINGS)
    dev = np.abs(a.q[:, 1:]).max()                     # the deviations (not theta_c)
    assert np.abs(a.q - b.q).max() > 1e-3 * dev        # measured 1.9e-2 of them


def test_time_step_check_is_a_frozen_result() -> None:
    c = TimeStepCheck(omega_dt=2.5, frequency_hz=1.41e4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.omega_dt = 1.0  # type: ignore[misc]
    assert "1.41e+04 Hz" in c.warning(3e-5) and "2.5 > 2" in c.warning(3e-5)
    assert TimeStepCheck(1.9, 1e4).warning(3e-5) == ""


def test_partial_save_writes_by_time_and_finalizes(tmp_path: Path) -> None:
    from planetflex.results.io import read_dataset
    from planetflex.runs.partial import PartialSave

    def part(t0: float) -> xr.Dataset:
        t = t0 + np.arange(4) * 1e-3
        return xr.Dataset({"theta_c": (("time",), 2 * t)}, coords={"time": t})

    saver = PartialSave(tmp_path, every=3600.0, level=1, chunk=4, precision="float64")
    saver.add(part(0.0))                       # the first chunk: not yet an hour
    saver.add(part(0.004))
    assert not list((tmp_path / "results.partial").glob("*.nc"))
    saver.save(force=True)                     # one file per chunk (no joined copy)
    assert len(list((tmp_path / "results.partial").glob("*.nc"))) == 2
    assert saver.chunks == []                  # streamed: no sample kept in memory
    path = saver.finalize("completed", "", attrs={"status": "completed", "message": ""})
    back = read_dataset(path)
    expected = 2 * np.concatenate([part(0.0).time.values, part(0.004).time.values])
    np.testing.assert_array_equal(back.theta_c.values, expected)
    assert back.time.size == 8
    from planetflex.runs import partial

    capped = PartialSave(tmp_path / "capped", every=3600.0, level=1, chunk=4,
                         precision="float64")
    for i in range(partial.MAX_PENDING):       # however long save_every: at most this many
        capped.add(part(0.004 * i))            # chunks wait in memory
    assert len(list((tmp_path / "capped" / "results.partial").glob("*.nc"))) == \
        partial.MAX_PENDING and capped.samples == 4 * partial.MAX_PENDING
    none = PartialSave(None, every=0.0, level=1, chunk=4, precision="float64")
    none.add(part(0.0))
    assert none.finalize("completed", "", {}) is None and none.joined().time.size == 4
