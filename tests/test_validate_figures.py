"""``planetflex validate`` rows of Figs. 19/27, 24 (dynamic spectrum) and 29-35 (issue 14).

References the code does not produce: the total contact ratios of Tan et al. 2023 Table 2
(the loaded share of a slot is eps_gamma / L), the torque ratio of the dip (the mean mesh load
follows the input torque at steady state), a closed-form synthetic ring-tooth signal (the
spectrum row), and the paper's stated orders (RFCDM against RM) checked against the model on a
short coarse case; every test also runs the row on a broken input and asserts that the
verdict changes (the mutation is written beside it). Figs. 17 and 24 (quasi-static) are
tested on the real model in tests/test_rfcdm.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from planetflex.config import load_config
from planetflex.results.metrics import select_window
from planetflex.runs.driver import run_dynamics
from planetflex.validation import ringshape, toothloads, torque
from planetflex.validation.geometry import TABLE2

#: the coarse CI meshes of tests/test_rfcdm.py (both parts in the shared cache)
COARSE = {"fe.ring.mesh.size": 0.25, "fe.ring.mesh.seat_size": 0.06,
          "fe.carrier.mesh.size": 0.2, "fe.carrier.mesh.seat_size": 0.1,
          "gears.stiffness.slices": 10, "solver.step": "compiled", "output.every": 10}
#: a short dip (the named dip's shape, 1 -> 0.25 -> 1 T0 with 5 ms ramps, compressed in time)
DIP = ([0.0, 0.1, 0.105, 0.2, 0.205], [1.0, 1.0, 0.25, 0.25, 1.0])
DROP = ([0.0, 0.05, 0.055], [1.0, 1.0, 0.01])


def _run(profile: tuple[list[float], list[float]], duration: float, model: str) -> xr.Dataset:
    cfg = load_config(overrides={**COARSE, "loads.profile": "custom",
                                 "loads.profile_time": profile[0],
                                 "loads.profile_torque": profile[1]})
    return run_dynamics(cfg, model, duration=duration)


@pytest.fixture(scope="module")
def dip() -> dict[str, xr.Dataset]:
    return {m: _run(DIP, 0.3, m) for m in ("rfcdm", "rm")}


@pytest.fixture(scope="module")
def drop() -> dict[str, xr.Dataset]:
    return {m: _run(DROP, 0.15, m) for m in ("rfcdm", "rm")}


def test_fig19_loaded_share_is_the_contact_ratio(dip: dict[str, xr.Dataset]) -> None:
    """RM at rated torque (0.1 s, about 2 mesh cycles): a slot's tooth is loaded for
    eps_gamma / 2 of the slot period, eps_gamma from Table 2 (measured 0.9036 / 0.9829
    against 0.90325 / 0.9834; default meshes 0.9034 / 0.9834). Mutation: counting ``tooth_load >= 0`` in loaded_share gives
    1.0 for both meshes and the row turns 'differs: unexplained' (seen)."""
    rm = select_window(dip["rm"], (0.0, 0.1))
    for mesh, eps in TABLE2.items():
        assert toothloads.loaded_share(rm, mesh) == pytest.approx(eps / 2, abs=0.005)
    row = toothloads.shape_row(rm, TABLE2, "quasistatic", "test")
    assert row.verdict == "agrees", row
    # the wrong contact ratios (transverse only would be ~0.1 lower) must not agree
    wrong = {m: e - 0.2 for m, e in TABLE2.items()}
    assert toothloads.shape_row(rm, wrong, "quasistatic", "test").verdict != "agrees"


def test_fig27_rm_closer_to_sd(dip: dict[str, xr.Dataset]) -> None:
    """Rated window of the short dip, coarse meshes: RM's tooth loads deviate less from the
    SD split (Eq. 35, from the RFCDM's mesh loads) than the RFCDM's, both meshes (measured
    d_RM / d_RFCDM 0.235 sun-planet, 0.705 ring-planet; default meshes 0.218 / 0.590).
    Mutation: the two runs swapped (RFCDM passed as RM) turns both rows 'differs:
    unexplained'."""
    rf, rm = (select_window(dip[m], (0.0, 0.1)) for m in ("rfcdm", "rm"))
    rows = toothloads.sd_rows(rf, rm, "quasistatic", "test")
    assert [r.verdict for r in rows] == ["agrees", "agrees"], rows
    assert all(r.value < 0.8 for r in rows)
    swapped = toothloads.sd_rows(rm.assign(sd_tooth_load=rf.sd_tooth_load), rf,
                                 "quasistatic", "test")
    assert all(r.verdict == "differs: unexplained" for r in swapped)
    # SD conserves the mesh load (Eq. 35): sum over slots = sum of the tooth loads
    np.testing.assert_allclose(rf.sd_tooth_load.sum("slot"), rf.tooth_load.sum("slot"),
                               rtol=1e-12, atol=1e-6)


def test_fig29_35_dip_rows(dip: dict[str, xr.Dataset]) -> None:
    """The short dip: the mean mesh load of the plateau is the torque ratio (0.25) of the
    rated one in both models (measured 0.2500 / 0.2509); planet 1, ring tooth 1 and ring
    hole 1 fall by more in RFCDM (measured fall ratios 4.61, 1.83, 1.56; default meshes and
    the named dip 4.71, 1.74, 1.53); the sun's equal fall (0.997) is its axial float (axial
    share 1.0000); max K_gamma rises at the onset in both (excess x 2.64 RFCDM, x 2.30 RM). Mutation: RFCDM and RM swapped turns the planet / tooth / hole rows
    'differs: unexplained'; the windows shifted so that 'onset' lies in the rated part
    (the fall at 0.15 s, in the plateau) leaves no K_gamma rise."""
    rf, rm = dip["rfcdm"], dip["rm"]
    rows = torque.displacement_rows(rf, rm, DIP[0], "quasistatic")
    assert [r.verdict for r in rows] == ["differs: explained", "agrees", "agrees", "agrees"]
    assert "axial float" in rows[0].reason
    swapped = torque.displacement_rows(rm, rf, DIP[0], "quasistatic")
    assert all(r.verdict == "differs: unexplained" for r in swapped[1:])
    load = torque.mesh_load_row(rf, rm, DIP[0], DIP[1], "quasistatic")
    assert load.verdict == "differs: explained" and load.value == pytest.approx(0.25, rel=0.02)
    kg = torque.kgamma_rows(rf, rm, DIP[0], "quasistatic")
    assert [r.verdict for r in kg] == ["agrees", "agrees"], kg
    late = [0.0, 0.15, 0.155, 0.2, 0.205]   # 'rated' holds the real onset, 'onset' the plateau
    assert all(r.verdict != "agrees" for r in torque.kgamma_rows(rf, rm, late, "quasistatic"))


def test_fig34_drop_loss_of_contact(drop: dict[str, xr.Dataset]) -> None:
    """The drop to 0.01 T0: the ring-planet meshes separate after it and never before, no
    slice force is negative (contact loss on; measured 1226 / 985 separated planet-samples
    RFCDM / RM). Mutation: the window 'after' ending before
    the drop (times shifted by 0.1 s) finds no separation and the row is 'differs:
    unexplained'."""
    rows = torque.drop_rows(drop["rfcdm"], drop["rm"], DROP[0], "quasistatic")
    assert rows[0].verdict == "agrees", rows[0]
    # RFCDM's tooth loads swing more than RM's in both slots (measured 1.18 / 1.19; default
    # meshes 1.22 / 1.14); against SD the order is not the paper's in one slot (0.89 / 1.07)
    assert rows[1].verdict == "agrees", rows[1]
    assert [r.item for r in rows[1:]] == [
        "Fig. 34 drop: tooth loads vary more in RFCDM than RM",
        "Fig. 34 drop: tooth loads vary more in RFCDM than SD"]
    late = [0.0, 0.14, 0.145]
    assert torque.drop_rows(drop["rfcdm"], drop["rm"], late, "quasistatic")[0].verdict == \
        "differs: unexplained"


def _ring_signal(low_order: int, n: int = 4000) -> xr.Dataset:
    """Ring teeth moving radially as cos(low_order (theta_c - phi_j)) (a lobe pattern turning
    with the carrier) plus a 1 % ripple at f_m on every tooth and a 50 um static offset
    (larger than the lobes: the row must remove the mean), over one revolution."""
    omega, zr = 1.3, 93
    t = (2 * math.pi / omega / n) * np.arange(n)          # one revolution: f_c, f_m on bins
    theta = omega * t
    phi = 2 * math.pi * np.arange(zr) / zr
    fm = zr * omega / (2 * math.pi)
    ur = (10e-6 * np.cos(low_order * (theta[:, None] - phi[None, :]))
          + 0.1e-6 * np.sin(2 * math.pi * fm * t)[:, None] + 50e-6)
    u = np.stack([ur * np.cos(phi), ur * np.sin(phi), np.zeros_like(ur)], axis=-1)
    return xr.Dataset(
        {"ring_tooth_displacement": (("time", "ring_tooth", "axis"), u),
         "carrier_speed": (("time",), np.full(n, omega))}, coords={"time": t})


def test_fig24_spectrum_row_on_a_closed_form_signal() -> None:
    """The largest line of tooth 1 at Np f_c within half a bin (5 lobes per revolution):
    'agrees'; with 4 or 6 lobes (the line one bin, f_c, off) 'differs: unexplained'. The
    f_m line of the signal (0.1 um) is reported. Mutation: without the mean removal in
    tooth_spectrum_row the 50 um offset is the largest line (0 Hz) and the first assert
    fails."""
    row = ringshape.tooth_spectrum_row(_ring_signal(5), 5)
    assert row.verdict == "agrees", row
    assert row.value == pytest.approx(5 * 1.3 / (2 * math.pi), abs=0.21)
    assert "at f_m 0.1000 um" in row.planetflex   # a 0.1 um sine on a bin
    for wrong in (4, 6):
        assert ringshape.tooth_spectrum_row(_ring_signal(wrong), 5).verdict == \
            "differs: unexplained"
