"""The Python side of the compiled time step (:mod:`planetflex.solve.stepkernel`).

:class:`CompiledLoop` is the reference time loop (:class:`planetflex.solve.integrator.
_TimeLoop`) whose steps are run by :func:`~planetflex.solve.stepkernel.advance`, many per
call, on the reference objects' own arrays. Between calls it does the rare work with the
reference methods (a new tooth pair: the mesh model's full evaluation; a pair entering or
leaving: ``EngagedCoupling.setup``, which rebuilds E; a held slice or the anti-cycling
safeguard: the whole step end of the reference code), flushes sample chunks, calls the
progress callback, and turns failures into the reference's errors. Scalars cross between the
two sides explicitly (:meth:`CompiledLoop._to_kernel`, :meth:`CompiledLoop._from_kernel`).

:func:`compiled_unsupported` says why a run cannot use the compiled step (then the
reference loop runs): a dense constant part (non-classical damping), a mesh that reads q
(``q_dofs``: the planet spin deviation), a load law that is not a
:class:`planetflex.system.loads.LoadLaw`, an explicit ``load_torque_slope``. A mesh model
without a compiled evaluation (``kernel_models``) is evaluated by Python at every step, the
rest of the step still compiled.
"""

from __future__ import annotations

import math
import threading
import time
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numpy.typing import NDArray

from planetflex.errors import SimulationError
from planetflex.solve import stepkernel as sk
from planetflex.solve.integrator import (
    INTERRUPTED,
    IntegrationResult,
    Progress,
    _Chunk,
    _TimeLoop,
)

if TYPE_CHECKING:
    from planetflex.solve.integrator import Integrator

FloatArray = NDArray[np.float64]

#: steps of input torque handed to the kernel per block
BLOCK = 8192


def compiled_unsupported(ig: Integrator) -> str:
    """Why the compiled step cannot run this integrator's problem ("" if it can)."""
    pb = ig.problem
    if not ig.diagonal:
        return "the constant part is dense (non-classical damping)"
    mesh = pb.mesh
    if mesh is not None:
        qd = getattr(mesh, "q_dofs", None)
        if qd is None or len(qd):
            return "the mesh model reads q (q_dofs)"
    if getattr(pb.load_torque, "kernel_form", None) is None:
        return "the load law is not a planetflex.system.loads.LoadLaw"
    if pb.load_torque_slope is not None:
        return "an explicit load_torque_slope"
    return ""


class CompiledLoop(_TimeLoop):
    """One run whose steps the compiled kernel does (module docstring)."""

    step_path = "compiled"
    #: as the reference loop's, and the kernel's structure (built anew from the arrays)
    _snapshot_reset = (*_TimeLoop._snapshot_reset, "kstate")

    def start(self, guard: bool = True) -> None:
        """As the reference, then one slice-state buffer (the kernel evaluates into it) and
        the kernel's fields."""
        super().start(guard)
        from planetflex.solve.coupling import EngagedCoupling

        if EngagedCoupling.MONOTONE_AFTER != sk.MONOTONE_AFTER:   # pragma: no cover
            raise SimulationError("stepkernel.MONOTONE_AFTER differs from the coupling's")
        self.st1 = self.st0
        ig, pb, cp, s = self.ig, self.ig.problem, self.cp, self.ig.settings
        self.sc = np.zeros(sk.N_SC)
        self.ic = np.zeros(sk.N_IC, dtype=np.int64)
        mesh = pb.mesh
        km = getattr(mesh, "kernel_models", None) if mesh is not None else None
        models = km(self.st0) if km is not None else None
        mesh_mode = sk.MESH_NONE if mesh is None else (
            sk.MESH_PYTHON if models is None else sk.MESH_COMPILED)
        if models is None:     # of the right types, never evaluated
            models = _placeholder_models()
        st = self.st0
        P, S, w = cp.P, cp.S, cp.w
        self.basisK = cp.Vab1 if S == 1 else np.zeros((P, 2, w))
        kind, T0, w0, xs, ys = pb.load_torque.kernel_form()  # type: ignore[attr-defined]
        stop = math.inf if self.stop_angle is None else float(self.stop_angle)
        cf = np.zeros(10)
        cf[[sk.LOAD_TOL, sk.RES_TOL, sk.RES_LIMIT, sk.MAX_DEV, sk.STOP, sk.THETA0, sk.T0,
            sk.DT, sk.LAW_T0, sk.LAW_W0]] = (s.load_tol, s.residual_tol, s.residual_limit,
                                             s.max_deviation, stop, self.theta0, self.t0,
                                             s.dt, T0, w0)
        ci = np.zeros(10, dtype=np.int64)
        ci[[sk.ROWS, sk.OUT_EVERY, sk.PROG_EVERY, sk.VERIFY, sk.CONTACT_LOSS,
            sk.MAX_CONTACT_IT, sk.MAX_LOAD_IT, sk.N_STEPS, sk.MESH_MODE, sk.LAW_KIND]] = (
            ig.rows, s.output_every,
            s.progress_every if self.progress is not None else 0,
            s.verify_pairs_every, s.contact_loss, s.max_contact_iterations,
            s.max_load_iterations, self.n_steps, mesh_mode, kind)
        xs = xs if xs.size >= 2 else np.zeros(2)
        ys = ys if ys.size >= 2 else np.zeros(2)
        prop = ig.propagator
        L = max(2 * P, 1)
        self._L = L
        self.tin = np.zeros(BLOCK + 2)
        self.fixed: dict[str, Any] = dict(
            Tz=prop.Tz, Ce=prop.Ce, phith=self.phith, gc=self.gc, cf=cf, ci=ci, law_x=xs,
            law_y=ys, k=st.k, c=st.c, e=st.e, V=st.V, dofs=st.dofs, win=cp.win,
            act_p=cp.act_p, key_act=cp.key_act, key_dofs=cp.key_dofs, tau=cp.tau, Tc=cp.Tc,
            Tc6=cp.Tc6, KC=cp.KC, KS=cp.KS, Mb=cp.Mb, h=cp.h, DD=cp.DD, F=cp.F, mn=cp.mn,
            act=cp.act, act_new=cp.new, prev_act=cp.prev_act, sep_prev=cp.sep_prev,
            flips=cp.holds.flips, released=cp.holds.released, promoted=cp.holds.promoted,
            Yz=cp.Yz, YeT=cp.YeT, YeJ=cp.YeJ, YeP=cp.YeP, g=cp.g, basis=self.basisK,
            tw=np.zeros((4 * w + 4, 2)), tr=np.zeros((4 * w + 4, 2), dtype=np.intp),
            A=np.zeros((L, L), order="F"),
            rhs=np.zeros((L, 2), order="F"), piv=np.zeros(L, dtype=np.int32),
            iw=np.zeros(8, dtype=np.int32), trans=np.zeros(1, dtype=np.uint8),
            xf=np.zeros((L, 2)), on=np.zeros(max(P, 1), dtype=np.intp), wf=np.zeros(16),
            wi=np.zeros(2, dtype=np.int64), known=np.zeros(3, dtype=np.bool_), Z=self.Z,
            Xh=self.Xh, sc=self.sc, ic=self.ic, tin=self.tin, mesh=models)
        self._phiE_id = -1
        self._work_nE = -1
        self.PT = np.zeros((0, 0))
        self.XK = np.zeros((0, 0))
        self.kstate: Any = None
        self._refresh_E()
        self.exits = 0                 # steps that left the kernel (reference work)
        # compile the kernel now (or wait for precompile's thread), not inside the timed loop
        t = time.perf_counter()
        self.ic[sk.BLOCK_N] = 0                           # advance returns at once
        self.chunk = self._new_chunk()
        sk.advance(self._kernel_state())
        self.counters.compile_time = time.perf_counter() - t
        self._exit_step = -1

    # ------------------------------------------------------------------ kernel fields
    def _refresh_E(self) -> None:
        """The engaged-set fields (after every rebuild of E); the kernel's structure is
        built anew by the next :meth:`_kernel_state`."""
        cp = self.cp
        if id(cp.PhiE) != self._phiE_id:
            self.PT = np.ascontiguousarray(cp.PhiE.T)
            self._phiE_id = id(cp.PhiE)
        nE, P = cp.nE, cp.P
        if cp.S > 1 and P:
            np.copyto(self.basisK, cp.basis_now)
        if nE != self._work_nE:
            self.XK = np.zeros((nE, self._L))
            self.X2 = np.zeros((2, nE))
            self._work_nE = nE
        rows = cp.idx[:, 0, :] - (2 * np.arange(P) * (nE + 1))[:, None]
        self.ic[sk.THETA_ROW] = cp.theta_row
        self.ic[sk.PUT_OK] = int(cp.put_ok)
        self.sc[sk.ROW_LL] = cp.rowLL
        self.engaged = dict(PT=self.PT, R2=cp.R2, WTf=cp.WTf, WTflat=cp.WTflat, idx=cp.idx,
                            QHt=cp.QHt, scale4=cp.scale4, qEe=cp.qEe, fE=cp.fE,
                            rows=np.ascontiguousarray(rows, dtype=np.intp), XK=self.XK,
                            X2=self.X2)
        self.kstate = None

    def _kernel_state(self) -> Any:
        """The kernel's structure of the current arrays (built anew after E or the chunk
        changed; its constructor is compiled once per process)."""
        if self.kstate is None:
            ch = self.chunk
            fields = dict(self.fixed, **self.engaged, ch_t=ch.t, ch_X=ch.X, ch_theta=ch.theta,
                          ch_Tin=ch.Tin, ch_TL=ch.TL, ch_f=ch.f, ch_d=ch.d, ch_c=ch.c)
            self.kstate = sk.KernelState(*(fields[name] for name in sk.FIELDS))
        return self.kstate

    def _fill_block(self, step0: int) -> None:
        """Input torque of steps ``step0 .. step0 + BLOCK + 1`` (as the reference calls it)."""
        s = self.ig.settings
        n = self.tin.size
        t = self.t0 + np.arange(step0, step0 + n) * s.dt
        f = self.ig.problem.input_torque
        vec = getattr(f, "at", None)
        self.tin[:] = vec(t) if vec is not None else [float(f(float(x))) for x in t]
        self.ic[sk.BLOCK0] = step0
        self.ic[sk.BLOCK_N] = n

    # ------------------------------------------------------------------ scalars
    def _to_kernel(self) -> None:
        cp, sc, ic = self.cp, self.sc, self.ic
        sc[sk.TIN] = self.Tin
        sc[sk.TS], sc[sk.TE] = self.Tin_known
        sc[sk.DTHETA] = self.dtheta
        sc[sk.T_USED], sc[sk.OMEGA_PREV], sc[sk.C_PREV] = cp.T_used, cp.omega_prev, cp.c_prev
        sc[sk.THETA_HAT], sc[sk.THETA_END] = cp.theta_hat, cp.theta_end
        sc[sk.MAX_RES], sc[sk.MAX_PRED] = self.max_res, self.max_pred
        ic[sk.SINCE_STATE], ic[sk.SINCE_VERIFY] = cp.since_state_check, cp.since_verify
        ic[sk.DIRTY] = int(cp.holds.dirty)
        ic[sk.USED] = self.chunk.used
        ic[sk.HAS_E] = int(cp.has_e)
        ic[sk.REBUILT] = int(cp.rebuilt)

    def _from_kernel(self) -> None:
        cp, sc, ic = self.cp, self.sc, self.ic
        self.Tin = float(sc[sk.TIN])
        self.Tin_known = (float(sc[sk.TS]), float(sc[sk.TE]))
        self.dtheta = float(sc[sk.DTHETA])
        cp.T_used, cp.omega_prev = float(sc[sk.T_USED]), float(sc[sk.OMEGA_PREV])
        cp.c_prev = float(sc[sk.C_PREV])
        cp.theta_hat, cp.theta_end = float(sc[sk.THETA_HAT]), float(sc[sk.THETA_END])
        self.max_res, self.max_pred = float(sc[sk.MAX_RES]), float(sc[sk.MAX_PRED])
        cp.since_state_check, cp.since_verify = int(ic[sk.SINCE_STATE]), int(ic[sk.SINCE_VERIFY])
        cp.holds.dirty = bool(ic[sk.DIRTY])
        self.chunk.used = int(ic[sk.USED])
        cp.has_e = bool(ic[sk.HAS_E])
        cp.rebuilt = bool(ic[sk.REBUILT])
        cp.carry = cp.act
        cp.win_key = b""             # the kernel moved the window: setup recomputes act_p

    # ------------------------------------------------------------------ running
    def execute(self) -> IntegrationResult:
        """Run the loop (as :meth:`_TimeLoop.execute`, the steps compiled)."""
        s = self.ig.settings
        t = time.perf_counter()
        if self.resumed:                              # restored: fresh buffers, same state
            self.chunk = self._new_chunk()
            self.kstate = None
            self.ic[sk.N_STEPS] = self.n_steps
            self.fixed["cf"][sk.STOP] = math.inf if self.stop_angle is None \
                else float(self.stop_angle)
        else:
            self.start()                              # (with the sample chunk)
            self.counters.setup_time = time.perf_counter() - t - self.counters.compile_time
            self._sample(self.t0, float(self.q0[self.ig.problem.theta_index]))
        status, message = 0, "reached t_end"
        wall0 = time.perf_counter()
        self.wall0 = wall0
        try:
            status, message = self._run(resume=self.resumed)
        except KeyboardInterrupt as exc:
            step = int(self.ic[sk.STEP]) + 1
            status = INTERRUPTED
            self.failure_message = str(exc) or "interrupted by the user"
            self.exit_code = getattr(exc, "exit_code", 130)
            self.failure_step = step
            self.failure_time = self.t0 + step * s.dt
            message = f"step {step} (t = {self.failure_time:.6g} s): {self.failure_message}"
        except (SimulationError, FloatingPointError, np.linalg.LinAlgError) as exc:
            step = int(self.ic[sk.STEP]) + 1
            status = -1
            self.failure_message = exc.args[0] if exc.args else str(exc)
            self.failure_step = step
            self.failure_time = self.t0 + step * s.dt
            message = f"step {step} (t = {self.failure_time:.6g} s): {self.failure_message}"
        self.counters.wall_time = time.perf_counter() - wall0
        self.counters.step_time = self.counters.wall_time - self.counters.output_time
        self._flush()
        return self._result(status, message)

    def _new_chunk(self) -> _Chunk:
        s = self.ig.settings
        return _Chunk(min(s.chunk_size, self.n_steps // s.output_every + 2), self.ig.rows,
                      self.ig.basis.n, self.ns)

    def _flush(self) -> None:
        self._counts()
        super()._flush()

    def _counts(self) -> None:
        """Move the kernel's work counters into the run's (and the coupling's)."""
        cp, c, ic = self.cp, self.counters, self.ic
        c.steps = int(ic[sk.STEP])
        cp.factorizations += int(ic[sk.N_FACT])
        cp.contact_iterations += int(ic[sk.N_CONTACT])
        cp.max_contact_iterations_seen = max(cp.max_contact_iterations_seen,
                                             int(ic[sk.MAX_CONTACT]))
        cp.load_iterations += int(ic[sk.N_LOAD])
        c.mesh_evaluations += int(ic[sk.N_MESH])
        c.separations += int(ic[sk.N_SEP])
        c.reattachments += int(ic[sk.N_REA])
        c.residual_exceedances += int(ic[sk.N_RESEX])
        for i in (sk.N_FACT, sk.N_CONTACT, sk.N_LOAD, sk.N_MESH, sk.N_SEP, sk.N_REA,
                  sk.N_RESEX):
            ic[i] = 0
        c.factorizations, c.contact_iterations = cp.factorizations, cp.contact_iterations
        c.max_contact_iterations = cp.max_contact_iterations_seen
        c.load_iterations = cp.load_iterations
        c.coordinate_set_changes = cp.coordinate_set_changes
        c.held_slices = cp.held
        c.compiled_steps = int(ic[sk.N_KERNEL])
        c.step_exits = self.exits

    def _run(self, resume: bool = False) -> tuple[int, str]:
        """The event loop around the kernel (``resume``: from a restored state, where the
        last one stopped); returns (status, message)."""
        ic = self.ic
        s = self.ig.settings
        if not resume:
            self._fill_block(1)
            ic[sk.PHASE] = sk.PH_START
        self._to_kernel()
        full = False
        while True:
            ev = sk.advance(self._kernel_state())
            self._from_kernel()
            step = int(ic[sk.STEP]) + 1                  # the step in progress
            theta_p = float(self.sc[sk.THETA_P])
            if ev == sk.EV_BLOCK:
                self._fill_block(step)
            elif ev in (sk.EV_MESH, sk.EV_TEETH, sk.EV_PAIRS):
                self._exit(step, ev != sk.EV_MESH)
                if ev == sk.EV_PAIRS:
                    self.cp.setup(self.st1)
                else:
                    self._step_mesh(theta_p)
                self._refresh_E()
                ic[sk.PHASE] = sk.PH_END
            elif ev == sk.EV_REFERENCE:
                self._exit(step, True)
                self._step_end(float(self.sc[sk.TIN1]))
                stop = self._after_step(step, self.t0 + step * s.dt, theta_p)
                self.cp.holds.start_step()               # what the next step does first
                self._refresh_E()
                ic[sk.STEP] = step
                ic[sk.XH_READY] = 0
                ic[sk.PHASE] = sk.PH_START
                if stop:
                    return 1, "reached stop_angle"
                if step == self.n_steps:
                    return 0, "reached t_end"
            elif ev in (sk.EV_CHUNK, sk.EV_PROGRESS, sk.EV_STOP, sk.EV_DONE):
                done = step - 1                          # the kernel finished it
                if self.chunk.used == self.chunk.t.size:
                    self._flush()
                    self.chunk = self._new_chunk()
                    self.kstate = None
                    full = True
                if self.progress is not None and done % s.progress_every == 0:
                    self._call_progress(done)
                if ev == sk.EV_STOP:
                    return 1, "reached stop_angle"
                if ev == sk.EV_DONE:
                    return 0, "reached t_end"
            else:
                raise SimulationError(self._failure(ev))
            if self.chunk.used == self.chunk.t.size:     # full after a reference step
                self._flush()
                self.chunk = self._new_chunk()
                self.kstate = None
                full = True
            if self._chunk_done:                         # filled by a reference step
                self._chunk_done = False
                self.kstate = None
                full = True
            if full and self.on_state is not None:       # a chunk boundary (_TimeLoop)
                self.on_state(self, int(ic[sk.STEP]))
            full = False
            self._to_kernel()

    def _exit(self, step: int, count: bool) -> None:
        """Count step ``step`` as one that left the kernel (once)."""
        if count and step != self._exit_step:
            self.exits += 1
            self._exit_step = step

    def _call_progress(self, step: int) -> None:
        assert self.progress is not None
        el = time.perf_counter() - self.wall0
        self.progress(Progress(step, self.t0 + step * self.ig.settings.dt, self.cp.theta_end,
                               float(self.phith @ self.X[1]),
                               step / el if el > 0 else float("nan"), step / self.n_steps))

    def _failure(self, ev: int) -> str:
        """The reference code's message for a failure event."""
        s = self.ig.settings
        v = float(self.sc[sk.RES])
        if ev == sk.EV_NONFINITE:
            return "the state is not finite (the run diverged)"
        if ev == sk.EV_RESIDUAL:
            return (f"equation-of-motion residual {v:.3g} exceeds residual_limit = "
                    f"{s.residual_limit:g}")
        if ev == sk.EV_DEVIATION:
            return (f"a coordinate deviates by {v:.3g} from rigid rolling (> max_deviation = "
                    f"{s.max_deviation:g}): the run diverged")
        if ev == sk.EV_LAYOUT:
            return ("slice mesh vectors left the affine pair layout (slices moved within a "
                    "pair?); declare mesh.pair_size = 1")
        return f"compiled step: unknown event {ev}"       # pragma: no cover


def placeholder_fields(models: int = 1) -> dict[str, Any]:
    """Tiny arrays of the types of every :data:`~planetflex.solve.stepkernel.FIELDS` entry
    of a real run (``models``: mesh models, 2 with both flanks), for compiling the kernel
    before a run exists (:func:`precompile`); tests/test_compiled_step.py checks that the
    types are those of a real run."""
    f1, f2, f3 = np.zeros(2), np.zeros((2, 2)), np.zeros((2, 2, 2))
    i1, i2, i3 = (np.zeros(2, dtype=np.int64), np.zeros((2, 2), dtype=np.int64),
                  np.zeros((2, 2, 2), dtype=np.int64))
    b1, b2 = np.zeros(2, dtype=np.bool_), np.zeros((2, 2), dtype=np.bool_)
    KS = np.zeros((3, 6, 2))
    YeT = np.zeros((6, 2))
    fields: dict[str, Any] = dict(
        Tz=f3, Ce=f2, phith=f1, gc=f1, cf=f1, ci=i1, law_x=f1, law_y=f1, k=f1, c=f1, e=f1,
        V=f2, dofs=i2, win=b2, act_p=b1, key_act=b1, key_dofs=i2, tau=f2, Tc=f3, Tc6=f3,
        KC=f3, KS=KS, Mb=KS[:, :4, :].reshape(3, 2, 4), h=KS[:, 4:6, 0], DD=f3, F=f2, mn=f2,
        act=b2, act_new=b2, prev_act=b2, sep_prev=b2, flips=np.zeros((2, 2), dtype=np.int8),
        released=b2, promoted=b2, Yz=f2, YeT=YeT,
        YeJ=YeT.reshape(3, 2, 2)[:2].transpose(0, 2, 1), YeP=YeT.reshape(3, 4, 1), g=f1,
        basis=f3, PT=f2, R2=f3, WTf=f2, WTflat=f1, idx=i3, QHt=f2, scale4=f2, qEe=f2, fE=f1,
        rows=i2, XK=f2, X2=f2, tw=f2, tr=i2, A=np.zeros((2, 2), order="F"),
        rhs=np.zeros((2, 2), order="F"), piv=np.zeros(2, dtype=np.int32),
        iw=np.zeros(2, dtype=np.int32), trans=np.zeros(1, dtype=np.uint8), xf=f2, on=i1,
        wf=f1, wi=i1, known=b1, Z=f2, Xh=f2, sc=np.zeros(sk.N_SC),
        ic=np.zeros(sk.N_IC, dtype=np.int64), tin=f1, ch_t=f1, ch_X=f3, ch_theta=f1,
        ch_Tin=f1, ch_TL=f1, ch_f=f2, ch_d=f2, ch_c=np.zeros((2, 2), dtype=np.int8),
        mesh=_placeholder_models() * models)
    return fields


_PRECOMPILED: dict[tuple[int, bool], Any] = {}


def precompile(models: int = 1, background: bool = True, step: bool = True) -> None:
    """Compile the mesh evaluation and (``step``) the kernel's structure and
    :func:`~planetflex.solve.stepkernel.advance` for runs with ``models`` mesh models (1; 2
    with both flanks), in a background thread or (``background = False``) now: numba
    compiles in memory once per process (docs/ARCHITECTURE.md). ``run_dynamics`` compiles
    in the foreground, as its own stage (``timings["compile"]``): numba's compiler holds the
    GIL most of the time, so a background compile mostly delays the other thread.
    Idempotent."""
    key = (models, step)
    if key in _PRECOMPILED or (models, True) in _PRECOMPILED:
        return

    def work() -> None:
        from planetflex.gearmesh.kernels import evaluate_slices

        fields = placeholder_fields(models)
        slot, fill = fields["mesh"][0]
        evaluate_slices.compile(tuple(numba.typeof(a) for a in (0.0, False, slot, fill)))
        if step:
            fields["ic"][sk.BLOCK_N] = 0              # advance returns at once (EV_BLOCK)
            sk.advance(sk.KernelState(*(fields[name] for name in sk.FIELDS)))

    if not background:
        work()
        _PRECOMPILED[key] = True
        return
    thread = threading.Thread(target=work, name="planetflex-precompile", daemon=True)
    _PRECOMPILED[key] = thread
    thread.start()


def _placeholder_models() -> tuple[tuple[tuple[Any, ...], tuple[Any, ...]], ...]:
    """(slot, fill) arguments of the types of a real mesh model, for runs whose mesh Python
    evaluates (the kernel then never calls them)."""
    f1, i3 = np.zeros(1), np.zeros((1, 1, 1), dtype=np.int64)
    f3, f4 = np.zeros((1, 1, 1)), np.zeros((1, 1, 1, 1))
    slot = (f1, 1.0, 1.0, f3, 1.0, 1.0, f3, i3, i3.copy())
    f5 = np.zeros((1, 1, 1, 1, 1))
    fill = (f3, f1, f1, 1.0, True, f1, f1, f1, f1, np.zeros(1, dtype=np.int64), 1.0, f1, f1,
            np.zeros((1, 1, 1)), np.zeros((1, 1, 1)), f1, 1, 0, np.zeros((1, 1), dtype=np.int64),
            np.zeros((1, 1)), np.zeros((1, 1, 1)), f1, f5, f1, f1, f1, False, f4, f4,
            np.zeros((1, 1, 1, 1), dtype=np.bool_), f4, f4, f5.copy(), f4.copy(),
            np.zeros((4, 6)))
    return ((slot, fill),)
