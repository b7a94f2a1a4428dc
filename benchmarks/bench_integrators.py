"""Benchmark of the time integrators (DESIGN.md section 4; not a test).

Prints, for PIM and Newmark/HHT, steps per second and wall seconds per carrier revolution
(1.3 rad/s at dt = 3e-5 s: 2 pi / (1.3 dt) = 1.61e5 steps), the share of the mesh
evaluation, and the same problem integrated over a short window by
``scipy.integrate.solve_ivp`` at matching accuracy (the loosest rtol whose error against a
fine reference is at most the integrator's), as a wall-time ratio measured in the same run.

Problems:
(a) the rigid model (RM) -- the real one from ``planetflex.solve.driver.build_model`` when
    the system package provides it, else a synthetic problem of its size and structure
    (102 DOFs, 5 planets x 2 meshes x 4 slots = 40 rank-2 tooth pairs of 20 slices);
(b) the flexible model (RFCDM) -- the real one when assembled, else a synthetic problem of
    its size (136 nodes x 6 + 120 modal coordinates + theta_c = 937 DOFs) whose ring-tooth
    nodes engage and disengage as the carrier turns;
(c) the RM with both flanks of every tooth (``solver.coast_flanks``; PIM only).
The headline figures time the loop with the mesh evaluation included; the mesh evaluation is
timed inside the loop and the integrator's own cost is the difference. Timings are wall clock,
the best of three runs (the machine is shared; the process CPU time per revolution is
printed too, and the quietest window of 200 steps within the runs, a bound on an idle
machine's cost, with the load average before and after); BLAS is limited to one thread
(threadpoolctl). The start is rated rolling speed with the deviations at rest.

Usage: ``python benchmarks/bench_integrators.py [--steps N] [--quick] [--no-ivp]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from threadpoolctl import threadpool_limits

from planetflex.solve.contract import DynamicProblem, SliceState
from planetflex.solve.integrator import Integrator, IntegratorSettings
from planetflex.solve.newmark import Newmark
from planetflex.solve.pim import PIM

DT = 3e-5
OMEGA_C = 1.3
STEPS_PER_REV = 2 * math.pi / (OMEGA_C * DT)


# ---------------------------------------------------------------------------- synthetic
@dataclasses.dataclass
class SyntheticMesh:
    """Tooth pairs of ``S`` slices, rank 2 each, vectors turning with theta_c, slices
    entering and leaving their windows, ring-side dofs optionally moving tooth to tooth."""

    sun: np.ndarray                 # (6,) dofs
    planets: np.ndarray             # (Np, 6) dofs
    ring_nodes: np.ndarray          # (Nr, 6) dofs of ring-tooth nodes (Nr = 1: rigid ring)
    slots: int = 4
    S: int = 20
    k_pair: float = 1.5e10          # N/m per pair (summed over its slices)
    zr: int = 93
    zp: int = 29

    def __post_init__(self) -> None:
        Np = self.planets.shape[0]
        self.Np = Np
        self.P = Np * 2 * self.slots
        self.n_slices = self.P * self.S
        self.width = 12
        self.pair_size = self.S
        self.q_dofs = np.zeros(0, dtype=np.intp)
        rng = np.random.default_rng(7)
        self.a = rng.normal(size=(self.P, 12))
        self.b = 0.2 * rng.normal(size=(self.P, 12))
        self.z = np.linspace(-0.25, 0.25, self.S)
        self.psi = 2 * math.pi * np.arange(Np) / Np
        self.phase = rng.uniform(0, 1, self.P)
        self.pl = np.repeat(np.arange(Np), 2 * self.slots)           # planet of each pair
        self.ring_pair = np.tile(np.r_[np.zeros(self.slots, bool), np.ones(self.slots, bool)],
                                 Np)
        self._V = np.zeros((self.P, self.S, 12))
        self._s = np.zeros((self.P, self.S))

    def evaluate(self, theta_c: float, q: np.ndarray, out: SliceState) -> None:
        P, S = self.P, self.S
        ang = self.psi[self.pl] + theta_c
        c, s = np.cos(ang), np.sin(ang)
        a = self.a.copy()
        b = self.b.copy()
        for arr in (a, b):                               # global-frame side turns
            x, y = arr[:, 0].copy(), arr[:, 1].copy()
            arr[:, 0], arr[:, 1] = c * x - s * y, s * x + c * y
        np.multiply(self.z[None, :, None], b[:, None, :], out=self._V)
        self._V += a[:, None, :]
        out.V[:] = self._V.reshape(-1, 12)
        cyc = self.zr * theta_c / (2 * math.pi) / self.slots + self.phase   # mesh cycles
        u = np.mod(cyc, 1.0)
        np.subtract(u[:, None], 0.15 * (self.z[None, :] + 0.25), out=self._s)
        inside = (self._s >= 0) & (self._s <= 0.9)
        k = (self.k_pair / S) * (0.7 + 0.3 * np.sin(math.pi * np.clip(self._s / 0.9, 0, 1)))
        out.k[:] = (k * inside).reshape(-1)
        out.c[:] = out.k * (2 * 0.05 / (2 * math.pi * 300.0))
        out.e[:] = 0.0
        nr = self.ring_nodes.shape[0]
        tooth = (np.floor(cyc).astype(np.int64) * self.slots
                 + (self.psi[self.pl] * self.zr / (2 * math.pi)).astype(np.int64)) % nr
        side = np.where(self.ring_pair[:, None], self.ring_nodes[tooth], self.sun[None, :])
        D = out.dofs.reshape(P, S, 12)
        D[:, :, :6] = side[:, None, :]
        D[:, :, 6:] = self.planets[self.pl][:, None, :]


def _spd_chain(n: int, k: float, rng: np.random.Generator) -> np.ndarray:
    K = np.zeros((n, n))
    for i in range(n - 1):
        kk = k * rng.uniform(0.5, 1.5)
        K[i, i] += kk
        K[i + 1, i + 1] += kk
        K[i, i + 1] -= kk
        K[i + 1, i] -= kk
    return K


def synthetic_problem(flexible: bool) -> DynamicProblem:
    """A problem of the RM's (102 DOFs) or the RFCDM's (937 DOFs) size and structure."""
    rng = np.random.default_rng(11)
    Np = 5
    if flexible:
        blocks = {"ring": 93 * 6, "holes": 20 * 6, "carrier": 8 * 6, "planets": Np * 6,
                  "shaft": 10 * 6, "modes": 120}
    else:
        blocks = {"ring": 6, "holes": 0, "carrier": 6, "planets": Np * 6, "shaft": 10 * 6,
                  "modes": 0}
    off, start = {}, 1
    for name, size in blocks.items():
        off[name] = np.arange(start, start + size)
        start += size
    n = start
    m = rng.uniform(50.0, 500.0, n)
    m[off["modes"]] = 1.0
    r = np.zeros(n)                                   # rolling ratios (theta_c coupling)
    r[off["planets"].reshape(Np, 6)[:, 1]] = 1.0      # planet tangential (orbit)
    r[off["planets"].reshape(Np, 6)[:, 5]] = 1 - 93 / 29
    r[off["shaft"].reshape(10, 6)[:, 5]] = 1 + 93 / 32
    M = np.diag(m)
    M[0, 0] = 2e3 + float(np.sum(m * r * r))
    M[0, 1:] = M[1:, 0] = (m * r)[1:]
    K = np.zeros((n, n))
    for name in ("ring", "holes", "carrier", "shaft"):
        idx = off[name]
        if idx.size:
            K[np.ix_(idx, idx)] += _spd_chain(idx.size, 5e9, rng) + np.diag(
                np.full(idx.size, 1e8))
    for i in range(Np):                               # planet bearings (not the spin)
        p = off["planets"].reshape(Np, 6)[i, :5]
        K[p, p] += 1e10
    shaft = off["shaft"].reshape(10, 6)
    K[shaft[:, 5], shaft[:, 5]] -= 1e8                # shaft spin not grounded (spline free
    K[np.ix_(shaft[:, 5], shaft[:, 5])] += _spd_chain(10, 4e8, rng)   # about the axis)
    mo = off["modes"]
    if mo.size:
        K[mo, mo] += (2 * math.pi * np.linspace(50.0, 1800.0, mo.size)) ** 2
        ring = off["ring"]
        cpl = 1e3 * rng.normal(size=(mo.size, ring.size))
        K[np.ix_(mo, ring)] += cpl
        K[np.ix_(ring, mo)] += cpl.T
        K[np.ix_(ring, ring)] += cpl.T @ np.diag(1.0 / np.diag(K)[mo]) @ cpl * 2.0
    C = (2 * 0.02 / (2 * math.pi * 300.0)) * K
    ring_nodes = off["ring"].reshape(-1, 6)
    mesh = SyntheticMesh(sun=shaft[0], planets=off["planets"].reshape(Np, 6),
                         ring_nodes=ring_nodes)
    T0 = 4e6
    ratio = 1 + 93 / 32
    rated = 1.3 * ratio
    Ts = T0 * 32 / 125
    return DynamicProblem(M=M, C=C, K=K, theta_index=0, load_index=int(shaft[-1, 5]),
                          speed_ratio=ratio, input_torque=lambda t: T0,
                          load_torque=lambda w: Ts * (w / rated) * abs(w / rated),
                          load_torque_slope=lambda w: 2 * Ts * abs(w) / rated ** 2, mesh=mesh)


def real_problem(flexible: bool, coast: bool = False) -> tuple[DynamicProblem | None, str]:
    """The real RM / RFCDM (``coast``: with both flanks, solver.coast_flanks) if the system
    package provides it."""
    try:
        from planetflex.config import load_config
        from planetflex.solve.driver import build_model
        from planetflex.system.loads import load_law, torque_profile
    except ImportError as exc:                       # pragma: no cover
        return None, f"not available ({exc})"
    cfg = load_config(overrides={"solver.coast_flanks": True} if coast else None)
    try:
        system = build_model(cfg, "rfcdm" if flexible else "rm")
    except Exception as exc:  # noqa: BLE001 - report why the real model did not run
        return None, f"not available ({str(exc).splitlines()[0][:90]})"
    zs, zr = cfg.gears.sun.teeth, cfg.gears.ring.teeth
    return system.problem(torque_profile(cfg.loads), load_law(cfg.loads, zs, zr)), "real"


# ---------------------------------------------------------------------------- measuring
def timed_mesh(mesh: object) -> tuple[object, list[float]]:
    acc = [0.0]
    ev = mesh.evaluate  # type: ignore[attr-defined]

    def evaluate(theta_c: float, q: np.ndarray, out: SliceState) -> None:
        t = time.perf_counter()
        ev(theta_c, q, out)
        acc[0] += time.perf_counter() - t

    wrapper = dataclasses.make_dataclass("Timed", [])()
    for name in ("n_slices", "width", "pair_size", "q_dofs"):
        if hasattr(mesh, name):
            setattr(wrapper, name, getattr(mesh, name))
    wrapper.evaluate = evaluate  # type: ignore[attr-defined]
    return wrapper, acc


def start_state(pb: DynamicProblem) -> tuple[np.ndarray, np.ndarray]:
    """Rated rolling speed, deviations at rest (the loop then loads the meshes)."""
    n = pb.M.shape[0]
    qd = np.zeros(n)
    qd[pb.theta_index] = OMEGA_C
    return np.zeros(n), qd


def bench_scheme(name: str, cls: type[Integrator], pb: DynamicProblem, steps: int,
                 repeat: int = 3, **extra: object) -> dict[str, float]:
    """Best of ``repeat`` runs (the machine is shared: the minimum is the cost)."""
    q0, qd0 = start_state(pb)
    window = 200
    s = IntegratorSettings(dt=DT, output_every=10, progress_every=window,
                           **extra)  # type: ignore[arg-type]
    best: dict[str, float] = {}
    quiet = (math.inf, math.inf)               # quietest window: (us/step, mesh us/step)
    for _ in range(repeat):
        mesh, acc = timed_mesh(pb.mesh)
        t = time.perf_counter()
        ig = cls(dataclasses.replace(pb, mesh=mesh), s)
        setup = time.perf_counter() - t
        marks: list[tuple[float, float]] = []

        def mark(_p: object, marks: list[tuple[float, float]] = marks,
                 acc: list[float] = acc) -> None:
            marks.append((time.perf_counter(), acc[0]))

        t = time.perf_counter()
        c0 = time.process_time()
        res = ig.run(steps * DT, q0=q0, qd0=qd0, progress=mark)
        cpu = time.process_time() - c0
        wall = time.perf_counter() - t
        for (ta, ma), (tb, mb) in zip(marks[:-1], marks[1:], strict=True):
            if (tb - ta) / window < quiet[0] * 1e-6:
                quiet = (1e6 * (tb - ta) / window, 1e6 * (mb - ma) / window)
        c = res.counters
        loop = c.wall_time
        if best and loop >= best["loop"]:
            continue
        best = {"setup": setup, "guard+start": wall - loop, "loop": loop, "steps": c.steps,
            "cpu_rev_s": (cpu - (wall - loop)) / c.steps * STEPS_PER_REV,
            "per_step_us": 1e6 * loop / c.steps, "mesh_us": 1e6 * acc[0] / c.mesh_evaluations,
            "rev_s": loop / c.steps * STEPS_PER_REV, "residual": res.max_residual,
            "rho": res.spectral_radius, "fact_per_step": c.factorizations / c.steps,
            "E_changes": c.coordinate_set_changes}
    best["quiet_us"], best["quiet_mesh_us"] = quiet
    return best


def ivp_ratio(pb: DynamicProblem, window_steps: int) -> str:
    """solve_ivp (RK45) at matching accuracy over a short window, linear contact law."""
    q0, qd0 = start_state(pb)
    n = pb.M.shape[0]
    T = window_steps * DT
    mesh = pb.mesh
    assert mesh is not None
    st = SliceState.empty(mesh.n_slices, mesh.width)
    chol = sla.cho_factor(pb.M)
    gw = np.zeros(n)
    gw[pb.theta_index] += pb.speed_ratio
    gw[pb.load_index] += 1.0
    eth = np.eye(n)[pb.theta_index]
    evals = [0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:n], y[n:]
        mesh.evaluate(float(q[pb.theta_index]), q, st)
        evals[0] += 1
        d = np.einsum("sw,sw->s", st.V, q[st.dofs]) - st.e
        dd = np.einsum("sw,sw->s", st.V, v[st.dofs])
        f = pb.input_torque(t) * eth - pb.load_torque(float(gw @ v)) * gw - pb.K @ q - pb.C @ v
        np.add.at(f, st.dofs.ravel(), (-(st.k * d + st.c * dd))[:, None].repeat(
            mesh.width, 1).ravel() * st.V.ravel())
        return np.concatenate([v, sla.cho_solve(chol, f)])

    def integ(cls: type[Integrator], dt: float) -> tuple[np.ndarray, float]:
        s = IntegratorSettings(dt=dt, output_every=int(round(DT * 10 / dt)), contact_loss=False,
                               stability_check=False)
        t = time.perf_counter()
        r = cls(pb, s).run(T, q0=q0, qd0=qd0)
        return r.q, time.perf_counter() - t

    ref, _ = integ(PIM, DT / 8)
    sample_t = np.arange(ref.shape[0]) * DT * 10
    dev = lambda q: q[:, 1:]  # noqa: E731
    scale = np.max(np.abs(dev(ref) - dev(ref)[:1]))
    out = []
    for cls in (PIM, Newmark):
        q, wall = integ(cls, DT)
        err = float(np.max(np.abs(dev(q) - dev(ref))) / scale)
        best = None
        for rtol in (1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
            evals[0] = 0
            t = time.perf_counter()
            sol = solve_ivp(rhs, (0.0, T), np.concatenate([q0, qd0]), method="RK45",
                            t_eval=sample_t, rtol=rtol, atol=rtol * 1e-6)
            w_ivp = time.perf_counter() - t
            e_ivp = float(np.max(np.abs(dev(sol.y[:n].T) - dev(ref))) / scale)
            if e_ivp <= err:
                best = (rtol, w_ivp, e_ivp, evals[0])
                break
        if best is None:
            out.append(f"{cls.__name__}: err {err:.2e}; solve_ivp never reached it")
        else:
            out.append(f"{cls.__name__}: err {err:.2e} in {wall:.3f} s; RK45 rtol {best[0]:g} "
                       f"err {best[2]:.2e} in {best[1]:.3f} s ({best[3]} RHS) -> "
                       f"ratio {best[1] / wall:.1f}x")
    return "; ".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="steps timed per case")
    ap.add_argument("--quick", action="store_true", help="fewer steps, no solve_ivp")
    ap.add_argument("--no-ivp", action="store_true", help="skip the solve_ivp comparison")
    args = ap.parse_args()
    steps = 600 if args.quick else args.steps
    with threadpool_limits(limits=1, user_api="blas"):
        for flexible, coast, label in ((False, False, "(a) rigid model (RM)"),
                                       (True, False, "(b) flexible (RFCDM)"),
                                       (False, True, "(c) RM, both flanks (coast_flanks)")):
            pb, how = real_problem(flexible, coast)
            if pb is None and coast:
                continue
            if pb is None:
                print(f"{label}: real model {how}; using the synthetic problem")
                pb = synthetic_problem(flexible)
                kind = "synthetic"
            else:
                kind = "real"
            mesh = pb.mesh
            # first evaluation outside the timing: it compiles the mesh kernel (numba, once
            # per process)
            t_c = time.perf_counter()
            mesh.evaluate(0.0, np.zeros(pb.M.shape[0]),  # type: ignore[union-attr]
                          SliceState.empty(mesh.n_slices, mesh.width))  # type: ignore[union-attr]
            t_c = time.perf_counter() - t_c
            print(f"{label} [{kind}]: n = {pb.M.shape[0]} DOFs, {mesh.n_slices} slices of "  # type: ignore[union-attr]
                  f"width {mesh.width}, pair_size {getattr(mesh, 'pair_size', '?')}; "  # type: ignore[union-attr]
                  f"first mesh evaluation (compiles the kernel) {t_c:.2f} s")
            # the synthetic RFCDM's random mesh geometry is not a consistent contact (pairs
            # loaded in tension flip in and out of contact): it runs with the linear law
            law = {"contact_loss": kind == "real" or not flexible}
            if not law["contact_loss"]:
                print("  (linear contact law: contact_loss = false)")
            schemes = (("PIM", PIM, {}), ("Newmark", Newmark, {}),
                       ("HHT-0.1", Newmark, {"hht_alpha": -0.1}))
            for name, cls, extra in schemes[:1] if coast else schemes:
                load0 = os.getloadavg()[0]
                r = bench_scheme(name, cls, pb, steps, **extra, **law)
                own = r["per_step_us"] - r["mesh_us"]
                q_own = r["quiet_us"] - r["quiet_mesh_us"]
                print(f"  {name:8s} {r['per_step_us']:7.1f} us/step "
                      f"({1e6 / r['per_step_us']:5.0f} steps/s), {r['rev_s']:5.1f} s per "
                      f"revolution (CPU time {r['cpu_rev_s']:5.1f} s); of which mesh evaluate "
                      f"{r['mesh_us']:5.1f} us, integrator "
                      f"{own:5.1f} us ({own * 1e-6 * STEPS_PER_REV:4.1f} s/rev); setup "
                      f"{r['setup']:.2f} s, guard {r['guard+start']:.2f} s, rho "
                      f"{r['rho']:.6f}, residual {r['residual']:.1e}, LU/step "
                      f"{r['fact_per_step']:.2f}")
                print(f"  {'':8s} quietest 200 steps: {r['quiet_us']:6.1f} us/step = "
                      f"{r['quiet_us'] * 1e-6 * STEPS_PER_REV:5.1f} s/rev (mesh "
                      f"{r['quiet_mesh_us']:5.1f} us, integrator {q_own:5.1f} us); load "
                      f"average {load0:.2f} -> {os.getloadavg()[0]:.2f}")
            if not (args.quick or args.no_ivp or coast):
                print("  solve_ivp:", ivp_ratio(pb, 200 if flexible else 400))


if __name__ == "__main__":
    main()
