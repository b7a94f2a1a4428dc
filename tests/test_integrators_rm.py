"""The integrators on the real rigid model (RM; issue 4, DESIGN.md 3.6).

Second method: PIM and Newmark (average acceleration) are different second-order schemes with
different error constants, so their difference on the same problem, sampled at the same
instants, must vanish as O(dt^2) -- a cross-check of both on the full multi-tooth mesh
(5 planets x 2 meshes x 2 tooth pairs x 10 slices, contact loss on, quadratic load law).

Discrete energy identity (DESIGN.md 3.6; ``planetflex.solve.stability.energy_audit``): the
average-acceleration rule balances work, dissipation, kinetic and potential energy and the
work of the changing mesh exactly (to round-off), PIM to O(dt^2); checked through a torque
drop that separates teeth.

Settings kept short for CI (about 15 s of CPU): ``gears.stiffness.slices = 10``, start from
the quasi-static equilibrium at rated speed (``planetflex.runs.driver.quasistatic_start``).
A whole revolution is too long for CI: the PIM-Newmark comparison uses the window
0.10-0.15 s, i.e. 0.05 s (about one mesh cycle at the 19.2 Hz mesh frequency; 1667 steps at
3e-5 s) after 0.1 s of settling; the slow-marked test does a whole revolution.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from planetflex.config import load_config
from planetflex.gearmesh.engagement import SUN
from planetflex.runs.driver import quasistatic_start
from planetflex.solve.contract import DynamicProblem
from planetflex.solve.integrator import IntegrationResult, IntegratorSettings
from planetflex.solve.newmark import Newmark
from planetflex.solve.pim import PIM
from planetflex.solve.stability import energy_audit
from planetflex.system.variants import build_system, dynamic_problem

SETTLE, T_END = 0.10, 0.15          # comparison window [SETTLE, T_END]: 0.05 s after settling
CUTOFF = 1000.0                     # Hz, low-pass of the mesh force


def _model(**overrides: object) -> tuple[DynamicProblem, np.ndarray, np.ndarray, tuple]:
    cfg = load_config(overrides={"gears.stiffness.slices": 10, **overrides})
    system = build_system(cfg, "rm")
    pb = dynamic_problem(cfg, "rm")
    q0, qd0 = quasistatic_start(system, cfg)
    e = pb.mesh.engagement  # type: ignore[union-attr]
    return pb, q0, qd0, (e.geometry.planets, 2, e.slots, e.slices)


@pytest.fixture(scope="module")
def rated() -> tuple[DynamicProblem, np.ndarray, np.ndarray, tuple]:
    return _model()


def _sun_mesh_force_planet1(res: IntegrationResult, shape: tuple) -> np.ndarray:
    """Planet 1's sun-planet mesh force: its slice forces summed over slots and slices."""
    f = res.slice_force.reshape(res.t.size, *shape)
    return f[:, 0, SUN].sum(axis=(1, 2))


def _difference(res_p: IntegrationResult, res_n: IntegrationResult,
                shape: tuple) -> tuple[float, float]:
    """Relative L2 difference of the 1 kHz low-passed force over the window, mean included
    and mean removed (Newmark as the denominator)."""
    np.testing.assert_allclose(res_p.t, res_n.t, rtol=0, atol=1e-12)   # same instants
    fs = 1.0 / (res_p.t[1] - res_p.t[0])
    sos = butter(4, CUTOFF, fs=fs, output="sos")                       # zero-phase below
    fp = sosfiltfilt(sos, _sun_mesh_force_planet1(res_p, shape))
    fn = sosfiltfilt(sos, _sun_mesh_force_planet1(res_n, shape))
    sel = res_p.t >= SETTLE
    fp, fn = fp[sel], fn[sel]
    rel = float(np.linalg.norm(fp - fn) / np.linalg.norm(fn))
    dp, dn = fp - fp.mean(), fn - fn.mean()
    rel_ac = float(np.linalg.norm(dp - dn) / np.linalg.norm(dn))
    return rel, rel_ac


def _pim_newmark(rated: tuple, t_end: float, every: int) -> list[tuple[float, float]]:
    """The differences at dt = 3e-5 s and 1.5e-5 s, sampled every ``every`` 3e-5 s."""
    pb, q0, qd0, shape = rated
    diffs = []
    for dt, ev in ((3e-5, every), (1.5e-5, 2 * every)):        # the same instants in both
        runs = [cls(pb, IntegratorSettings(dt=dt, output_every=ev)).run(
            t_end, q0=q0, qd0=qd0) for cls in (PIM, Newmark)]
        for r in runs:
            assert r.success and r.max_residual <= 1e-8
        diffs.append(_difference(*runs, shape))
    return diffs


def test_pim_and_newmark_agree_on_the_rigid_model(rated) -> None:
    (rel, rel_ac), (rel2, rel2_ac) = _pim_newmark(rated, T_END, 1)
    # measured: mean included 4.8e-6 -> 1.2e-6 (ratio 3.99); mean removed 6.1e-4 -> 1.5e-4
    # (ratio 3.99); mean force 5.67e5 N, its fluctuation 4.5e3 N rms
    assert rel <= 2e-5, rel                 # measured 4.8e-6
    assert rel / rel2 >= 3.0, (rel, rel2)
    assert rel_ac <= 2.5e-3, rel_ac         # measured 6.1e-4
    assert rel_ac / rel2_ac >= 3.0, (rel_ac, rel2_ac)


@pytest.mark.slow  # make test-all: 127 s of CPU with the compiled step (load 5), 1.3 GB
def test_pim_and_newmark_agree_over_a_revolution(rated) -> None:
    # the window: one whole carrier revolution (2 pi / 1.3 rad/s = 4.83 s) after the
    # 0.1 s of settling, sampled every 1.5e-4 s (Nyquist 3.3 kHz, above the 1 kHz cut-off);
    # about 1e6 steps in all
    (rel, rel_ac), (rel2, rel2_ac) = _pim_newmark(rated, SETTLE + 2 * np.pi / 1.3, 5)
    print(f"revolution: relative L2 {rel:.3e} -> {rel2:.3e}, mean removed {rel_ac:.3e} -> "
          f"{rel2_ac:.3e}")
    # measured (compiled step, defaults of issue 13): 8.27e-6 -> 2.07e-6 (ratio 4.0), mean
    # removed 2.01e-3 -> 5.04e-4 (ratio 4.0); was 4.9e-6 / 6.1e-4 before the merged defaults
    assert rel <= 2.5e-5, rel               # measured 8.27e-6
    assert rel / rel2 >= 3.0, (rel, rel2)
    assert rel_ac <= 6e-3, rel_ac           # measured 2.01e-3
    assert rel_ac / rel2_ac >= 3.0, (rel_ac, rel2_ac)


@pytest.fixture(scope="module")
def drop() -> tuple[DynamicProblem, np.ndarray, np.ndarray, tuple]:
    # the `drop` shape 1 -> 0.01 T0 over 5 ms, moved to 0.01 s (as tests/test_drop_profile.py)
    return _model(**{"loads.profile": "custom", "loads.profile_time": [0.0, 0.01, 0.015],
                     "loads.profile_torque": [1.0, 1.0, 0.01]})


def test_newmark_energy_audit_closes_to_round_off_through_a_torque_drop(drop) -> None:
    pb, q0, qd0, _ = drop
    res = Newmark(pb, IntegratorSettings(dt=3e-5, output_every=1)).run(0.04, q0=q0, qd0=qd0)
    assert res.success and res.max_residual <= 1e-8
    assert res.counters.separations > 0 and float(res.slice_force.min()) >= 0.0
    a = energy_audit(pb, res)
    # measured 2.3e-13 of the scale 1.2e4 J (dissipated 70 J, W_k up to 1.3 J), 504
    # separations
    assert a.relative <= 1e-10, a.relative
    assert np.all(np.diff(a.E_diss) >= -1e-12 * a.scale)
    assert np.max(np.abs(a.W_k)) > 1e-5 * a.scale            # the mesh did work


def test_pim_energy_audit_closes_to_second_order_through_a_torque_drop(drop) -> None:
    pb, q0, qd0, _ = drop
    rels = []
    for dt in (6e-5, 3e-5):
        res = PIM(pb, IntegratorSettings(dt=dt, output_every=1)).run(0.04, q0=q0, qd0=qd0)
        assert res.success and res.max_residual <= 1e-8 and res.counters.separations > 0
        rels.append(energy_audit(pb, res).relative)
    # measured 2.5e-4, 6.4e-5 (and 1.6e-5 at 1.5e-5 s): ratio 3.98, second order
    assert rels[1] <= 1e-3, rels
    assert 3.0 <= rels[0] / rels[1] <= 5.0, rels
