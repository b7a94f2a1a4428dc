"""Carrier FE, the disk cache, the component report and the pictures (issue 5), coarse mesh.

References: the full FE static solution (pins, paper Fig. 18), the full FE eigen-solution
(Table 4 style report), closed-form geometry of the master positions.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planetflex.config import load_config
from planetflex.errors import InputError
from planetflex.fe import cache
from planetflex.fe.component import to_component
from planetflex.fe.part import condense, condensed_part, full_model, part_key
from planetflex.fe.report import component_modes, pin_deflection

COARSE = {"fe.carrier.mesh.size": 0.16, "fe.carrier.mesh.seat_size": 0.08}


@pytest.fixture(scope="module")
def cfg(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    return load_config(None, dict(COARSE, **{"fe.cache_dir": str(tmp_path_factory.mktemp("c"))}))


@pytest.fixture(scope="module")
def model(cfg):  # noqa: ANN001, ANN201
    return full_model(cfg, "carrier")


@pytest.fixture(scope="module")
def pins(cfg, model):  # noqa: ANN001, ANN201
    return pin_deflection(cfg, force=1.0e6, model=model)


def test_pins_deflect_against_the_carrier_rotation_and_match_full_fe(pins) -> None:  # noqa: ANN001
    # paper Fig. 18: clockwise pin forces (planets driven by a counter-clockwise carrier),
    # input master fixed: every pin moves clockwise (negative tangential displacement)
    t = np.asarray(pins["tangential_cms"])
    assert t.shape == (5,) and np.all(t < 0)
    assert np.ptp(t) < 0.05 * abs(t.mean())         # 5 equal pins, equal deflection
    a, b = np.asarray(pins["pins_cms"]), np.asarray(pins["pins_fe"])
    assert np.linalg.norm(a - b) <= 1e-6 * np.linalg.norm(b)


def test_carrier_masters_and_component(cfg) -> None:  # noqa: ANN001
    part = condensed_part(cfg, "carrier")
    assert part.names == ("input", "upwind", "downwind", "pin.1", "pin.2", "pin.3", "pin.4",
                          "pin.5")
    assert part.positions[3] == pytest.approx([0.77, 0.0, 0.0], abs=1e-6)   # planet 1 on +X
    a = 2 * math.pi / 5
    assert part.positions[4] == pytest.approx([0.77 * math.cos(a), 0.77 * math.sin(a), 0.0],
                                              abs=1e-6)
    assert part.positions[0][2] < 0 < part.positions[2][2]          # upwind hub at -Z
    comp = to_component(part)
    assert comp.frame == "carrier"
    K = comp.K
    assert np.linalg.norm(K @ comp.rotation_z) <= 1e-9 * np.linalg.norm(K) * \
        np.linalg.norm(comp.rotation_z)


def test_cache_roundtrip_and_key(cfg) -> None:  # noqa: ANN001
    first = condensed_part(cfg, "carrier")        # built by the pin test or loaded
    again = condensed_part(cfg, "carrier")
    assert again.meta.get("cached") is True
    np.testing.assert_array_equal(first.K, again.K)
    d = cache.default_dir(cfg.fe.cache_dir)
    key = part_key(cfg, "carrier")
    with np.load(d / f"{key}.npz", allow_pickle=False) as z:     # no pickled objects inside
        assert z["K"].dtype == np.float64 and z["recovery"].dtype == np.float32
    other = load_config(None, dict(COARSE, **{"fe.cache_dir": cfg.fe.cache_dir,
                                              "fe.cutoff_hz": 1500.0}))
    assert part_key(other, "carrier") != key
    (d / f"{key}.json").rename(d / "moved.json")        # incomplete entry -> miss
    assert cache.load(d, key) is None
    (d / "moved.json").rename(d / f"{key}.json")
    assert cache.load(d, key) is not None


def test_component_report_and_pictures(cfg, model, pins, tmp_path: Path) -> None:  # noqa: ANN001
    from planetflex.plots.fe_plots import write_mode_shapes, write_pin_deflection

    rep = component_modes(cfg, "carrier", 10, model=model)
    for k in ("fe_hz", "cms_hz", "difference_percent", "boundary_conditions", "shapes"):
        assert k in rep
    fe, cms = np.asarray(rep["fe_hz"]), np.asarray(rep["cms_hz"])
    assert fe.size == 10 and np.all(np.diff(fe) >= 0) and fe[0] > 100.0
    sel = fe < 594.0
    assert sel.sum() >= 3 and np.abs(cms[sel] / fe[sel] - 1).max() < 1e-3
    assert "free" in rep["boundary_conditions"]
    files = write_mode_shapes(rep, tmp_path, count=2)
    assert len(files) == 2 and all(f.stat().st_size > 10_000 for f in files)
    p = write_pin_deflection(pins, tmp_path / "pins.png")
    assert p.stat().st_size > 10_000


def test_cutoff_that_keeps_no_modes_is_an_input_error(model) -> None:  # noqa: ANN001
    bad = load_config(None, dict(COARSE, **{"fe.cutoff_hz": 20.0, "fe.residual_vectors": 0}))
    with pytest.raises(InputError, match="fe.cutoff_hz = 20.0: keeps no fixed-interface mode"):
        condense(model, bad)


def test_build_stages_are_logged(cfg, model, caplog) -> None:  # noqa: ANN001
    """The command line shows the build stage beside its spinner: a build logs its
    reduction (with the DOF count of the full model), a cache hit logs nothing."""
    import logging

    condensed_part(cfg, "carrier")                               # cached by now (or built)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="planetflex.fe"):
        condensed_part(cfg, "carrier")
        assert not caplog.records
        condensed_part(cfg, "carrier", use_cache=False, model=model)
    msgs = [r.getMessage() for r in caplog.records]
    assert msgs == [f"carrier: Craig-Bampton reduction of {model.K.shape[0]} DOFs"]
