"""The time-integrator contract shared by PIM and Newmark/HHT (DESIGN.md 3.6, section 4).

An integrator advances a :class:`~planetflex.solve.contract.DynamicProblem`

    M q'' + (C + C_mesh) q' + (K + K_mesh) q = Tin(t) e_theta - T_L(omega_s) g_w + F_c + F_e

(paper Eq. 34; ``g_w = speed_ratio e_theta + e_load``, ``omega_s = g_w . q'``) from ``t0``
with a fixed step ``dt``. Every scheme is an affine step map of the constant part in modal
coordinates (:class:`~planetflex.solve.constant_part.LinearPropagator`),

    X_{k+1} = T X_k + Cs g_k + Ce g_{k+1},

and differs only in ``T, Cs, Ce``. Everything that is not constant is in ``g``: the input
torque and constant forces (known), and the *unknowns at the step end*, the slice forces and
the load torque, which the base class makes implicit (:mod:`planetflex.solve.coupling`).

Settings (:class:`IntegratorSettings`): ``dt``; ``output_every`` (sample every n-th step,
step 0 included); ``contact_loss``; PIM ``pim_order`` (N of 2^N) and ``pim_hold``
(``average``: ``(r_k + r_{k+1})/2`` held over the step, the default; ``linear``: the
first-order hold); ``hht_alpha`` in [-1/3, 0]; ``constant_part`` (``auto``: per-mode
exponential when damping is classical, dense matrices otherwise); the start-up stability
guard; residual tolerance and limit; iteration limits; ``max_deviation`` (a divergence
guard on the engaged coordinates); ``chunk_size`` (samples per on_chunk call);
``progress_every`` (steps per progress call); ``blas_threads`` (BLAS threads during the
loop, default 1: the per-step products are small; None leaves the pools alone).

Result (:class:`IntegrationResult`, like scipy's ``OdeResult``): ``status`` (0: reached
``t_end``; 1: reached ``stop_angle``; -1: failed), ``message``, sampled outputs (``t``,
``q``, ``qd``, ``theta_mesh`` the carrier angle the mesh was evaluated at, ``input_torque``
and ``load_torque`` as used by the scheme, ``slice_force``, ``slice_deflection`` (NaN outside
the contact window), ``contact`` (0 out of window, 1 separated, 2 carrying)), the work
counters (:class:`WorkCounters`), ``max_residual``, ``max_theta_prediction_error`` and the
guard's ``spectral_radius``.

Failure: a non-finite state, a coordinate beyond ``max_deviation``, a residual above
``residual_limit``, an active set or load iteration that does not settle stop the run; the
samples computed so far are kept (and passed to ``on_chunk``); ``run`` raises
:class:`IntegrationFailure` (a SimulationError naming step, time and cause, with
``.result``) unless ``raise_on_failure=False``.
"""

from __future__ import annotations

import contextlib
import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from planetflex.errors import SimulationError
from planetflex.solve.constant_part import LinearPropagator, ModalBasis, modal_basis
from planetflex.solve.contract import DynamicProblem, SliceState
from planetflex.solve.coupling import EngagedCoupling

if TYPE_CHECKING:
    from planetflex.config.output import Output
    from planetflex.config.solver import Solver

FloatArray = NDArray[np.float64]
_sum = np.add.reduce


@dataclass(frozen=True)
class IntegratorSettings:
    """Settings of a run (module docstring); defaults as in ``config.solver.Solver``."""

    dt: float = 3e-5
    output_every: int = 10
    contact_loss: bool = True
    pim_order: int = 20
    pim_hold: Literal["average", "linear"] = "average"
    hht_alpha: float = 0.0
    constant_part: Literal["auto", "modal", "dense"] = "auto"
    classical_tol: float = 1e-8
    stability_check: bool = True
    spectral_radius_tol: float = 1e-6
    stability_max_modes: int = 300
    residual_tol: float = 1e-8
    residual_limit: float = 1e-6
    max_contact_iterations: int = 50
    load_tol: float = 1e-12
    max_load_iterations: int = 20
    max_deviation: float = 1.0
    chunk_size: int = 2048
    progress_every: int = 2000
    verify_pairs_every: int = 64
    blas_threads: int | None = 1
    #: "compiled": the time step as one compiled loop (solve/stepkernel.py), falling back to
    #: "reference" (today's numpy loop, kept as the reference) where it does not apply
    step: Literal["compiled", "reference"] = "compiled"

    def __post_init__(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise SimulationError(f"dt = {self.dt!r} must be a positive finite number")
        if self.output_every < 1 or self.chunk_size < 1:
            raise SimulationError("output_every and chunk_size must be >= 1")
        if self.step not in ("compiled", "reference"):
            raise SimulationError(f"step = {self.step!r} must be 'compiled' or 'reference'")
        if not -1.0 / 3.0 - 1e-15 <= self.hht_alpha <= 0.0:
            raise SimulationError(f"hht_alpha = {self.hht_alpha!r} must be in [-1/3, 0]")

    @classmethod
    def from_config(cls, solver: Solver, output: Output | None = None, **overrides: object
                    ) -> IntegratorSettings:
        """Settings from the ``[solver]`` (and ``[output]``: ``every``) input sections
        (``overrides`` win; ``solver.step = "auto"`` gives ``compiled`` here, the run driver
        decides by the run's length: :func:`planetflex.runs.driver.step_path`)."""
        s = cls(dt=solver.dt, output_every=output.every if output is not None else 10,
                contact_loss=solver.contact_loss, pim_order=solver.pim_order,
                pim_hold=solver.pim_hold, hht_alpha=solver.hht_alpha,
                constant_part=solver.constant_part, stability_check=solver.stability_check,
                residual_limit=solver.residual_limit,
                max_contact_iterations=solver.max_contact_iterations,
                step="reference" if solver.step == "reference" else "compiled")
        return replace(s, **overrides)  # type: ignore[arg-type]


@dataclass
class WorkCounters:
    """What a run did: steps, mesh evaluations, factorizations, iterations, events."""

    steps: int = 0
    mesh_evaluations: int = 0
    factorizations: int = 0
    contact_iterations: int = 0
    max_contact_iterations: int = 0
    load_iterations: int = 0
    coordinate_set_changes: int = 0
    held_slices: int = 0
    separations: int = 0
    reattachments: int = 0
    residual_exceedances: int = 0
    wall_time: float = 0.0
    #: steps done by the compiled loop, and steps of it that returned to Python for rare
    #: work (a new tooth pair, a pair entering or leaving, a held slice; docs/solvers.md)
    compiled_steps: int = 0
    step_exits: int = 0
    #: wall time spent compiling (or waiting for the compilation of) the compiled step
    compile_time: float = 0.0
    #: wall time of the start (coupling set-up, stability guard; without compile_time), of
    #: the output (sample chunks formed and passed to on_chunk) and of the steps alone (the
    #: loop without its output)
    setup_time: float = 0.0
    output_time: float = 0.0
    step_time: float = 0.0

    @property
    def steps_per_second(self) -> float:
        """Steps per wall-clock second of the time loop."""
        return self.steps / self.wall_time if self.wall_time > 0 else float("nan")


@dataclass(frozen=True)
class Progress:
    """Passed to the progress callback every ``progress_every`` steps."""

    step: int
    t: float
    theta_c: float
    omega_c: float
    steps_per_second: float
    fraction: float


@dataclass(frozen=True)
class IntegrationResult:
    """Sampled outputs and diagnostics of a run (module docstring); physical coordinates."""

    status: int
    message: str
    scheme: str
    t: FloatArray
    q: FloatArray
    qd: FloatArray
    theta_mesh: FloatArray
    input_torque: FloatArray
    load_torque: FloatArray
    slice_force: FloatArray
    slice_deflection: FloatArray
    contact: NDArray[np.int8]
    counters: WorkCounters = field(default_factory=WorkCounters)
    max_residual: float = 0.0
    max_theta_prediction_error: float = 0.0
    spectral_radius: float = float("nan")
    stability_modes: int = 0
    constant_part: str = "modal"
    damping_defect: float = 0.0
    dt: float = 0.0
    output_every: int = 1
    #: "compiled" or "reference": the implementation of the step that ran
    step: str = "reference"
    #: with ``run(outputs=(Rq, Rv))``: the sampled ``q @ Rq.T`` and ``q' @ Rv.T`` (then ``q``
    #: and ``qd`` are empty, (samples, 0): only the requested rows are formed)
    y: FloatArray | None = None
    yd: FloatArray | None = None

    @property
    def success(self) -> bool:
        """True unless the run failed."""
        return self.status >= 0

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)


class IntegrationFailure(SimulationError):
    """A run that stopped (step, time, cause); ``result`` holds the samples computed."""

    def __init__(self, message: str, step: int | None, time: float | None,
                 result: IntegrationResult | None = None) -> None:
        super().__init__(message, step, time)
        self.result = result


class IntegrationInterrupted(IntegrationFailure, KeyboardInterrupt):
    """Ctrl-C during a run: ``result`` holds the samples computed so far. Both a
    :class:`SimulationError` (one line, no traceback, exit code 130 on the command line) and
    a ``KeyboardInterrupt`` (code that stops on interrupts still does)."""

    exit_code = 130


class StopRequested(KeyboardInterrupt):
    """Raised by a loop callback to stop the run at a step boundary as an interrupt (its
    message and ``exit_code`` are the interrupt's: 143 for SIGTERM)."""

    exit_code = 130


#: IntegrationResult.status of a run stopped by Ctrl-C (-1: failed; 0, 1: completed)
INTERRUPTED = -2

ChunkCallback = Callable[[IntegrationResult], None]
ProgressCallback = Callable[[Progress], None]


class Integrator(ABC):
    """Base of the schemes: the time loop (module docstring).

    Subclasses implement :meth:`_propagator` (the constant part's step map) and
    :meth:`_initial_state`; ``scheme`` names them.
    """

    scheme = "base"
    rows = 2

    def __init__(self, problem: DynamicProblem, settings: IntegratorSettings | None = None
                 ) -> None:
        self.problem = problem
        self.settings = settings or IntegratorSettings()
        s = self.settings
        self.basis: ModalBasis = modal_basis(problem.M, problem.K, problem.C,
                                             problem.theta_index, s.classical_tol)
        if s.constant_part == "modal" and not self.basis.classical:
            raise SimulationError(
                f"constant_part = 'modal' needs classical damping; Phi^T C Phi has a relative "
                f"off-diagonal norm {self.basis.damping_defect:.3g} > {s.classical_tol:.3g}")
        self.diagonal = s.constant_part != "dense" and self.basis.classical
        self.propagator: LinearPropagator = self._propagator(self.basis, self.diagonal)

    # ------------------------------------------------------------------ scheme hooks
    @abstractmethod
    def _propagator(self, basis: ModalBasis, diagonal: bool) -> LinearPropagator:
        """The constant part's step map of the scheme (PIM: the 2^N exponential; Newmark/HHT:
        the modal amplification matrices)."""

    def _initial_state(self, z: FloatArray, zd: FloatArray, g0: FloatArray) -> FloatArray:
        """Stacked modal state (rows, n) at the start, given the start modal force."""
        X = np.zeros((self.rows, z.size))
        X[0], X[1] = z, zd
        return X


    # ------------------------------------------------------------------ running
    def run(self, t_end: float, *, t0: float = 0.0, q0: FloatArray | None = None,
            qd0: FloatArray | None = None, stop_angle: float | None = None,
            on_chunk: ChunkCallback | None = None, progress: ProgressCallback | None = None,
            raise_on_failure: bool = True,
            outputs: tuple[FloatArray, FloatArray] | None = None,
            prepare: Callable[[_TimeLoop], None] | None = None) -> IntegrationResult:
        """Integrate from ``t0`` to ``t_end`` (or until theta_c has advanced ``stop_angle``).

        ``q0``, ``qd0`` default to rest. ``outputs = (Rq, Rv)``: sample only ``y = Rq q`` and
        ``yd = Rv q'`` (rows of physical coordinates, composed with the modes once) instead
        of q and q'. ``prepare(loop)``: called with the loop before it runs (the run layer
        sets its restart-file writer there, or restores it from a restart file). See the
        module docstring for the result and failure.
        """
        loop = self._loop(t0, t_end, q0, qd0, stop_angle, on_chunk, progress)
        loop.outputs = outputs
        blas = self.settings.blas_threads   # the step's products are small: threads only
        with threadpool_limits(limits=blas, user_api="blas") if blas is not None \
                else contextlib.nullcontext():  # add overhead and contention
            if prepare is not None:
                prepare(loop)
            result = loop.execute()
        if result.status == INTERRUPTED:            # never swallowed
            err = IntegrationInterrupted(loop.failure_message, loop.failure_step,
                                         loop.failure_time, result)
            err.exit_code = loop.exit_code
            raise err
        if not result.success and raise_on_failure:
            raise IntegrationFailure(loop.failure_message, loop.failure_step,
                                     loop.failure_time, result)
        return result

    def compiled_unsupported(self) -> str:
        """Why this problem runs on the reference step with ``step = "compiled"`` ("" if it
        does not: the compiled loop runs)."""
        from planetflex.solve.steploop import compiled_unsupported  # noqa: PLC0415

        return compiled_unsupported(self)

    def _loop(self, t0: float, t_end: float, q0: FloatArray | None, qd0: FloatArray | None,
              stop_angle: float | None, on_chunk: ChunkCallback | None,
              progress: ProgressCallback | None) -> _TimeLoop:
        if self.settings.step == "compiled" and not self.compiled_unsupported():
            from planetflex.solve.steploop import CompiledLoop  # noqa: PLC0415

            return CompiledLoop(self, t0, t_end, q0, qd0, stop_angle, on_chunk, progress)
        return _TimeLoop(self, t0, t_end, q0, qd0, stop_angle, on_chunk, progress)

    def spectral_radius(self, t0: float = 0.0, q0: FloatArray | None = None,
                        qd0: FloatArray | None = None) -> tuple[float, int]:
        """Spectral radius of the step map at the start state and the modes it used."""
        loop = _TimeLoop(self, t0, t0 + self.settings.dt, q0, qd0, None, None, None)
        loop.start(guard=False)
        return loop.rho, loop.rho_modes


class _Chunk:
    """Preallocated sample buffers of one chunk (allocated per chunk, never per step)."""

    def __init__(self, size: int, rows: int, n: int, ns: int) -> None:
        self.t = np.zeros(size)
        self.X = np.zeros((size, 2, n))
        self.theta = np.zeros(size)
        self.Tin = np.zeros(size)
        self.TL = np.zeros(size)
        self.f = np.zeros((size, ns))
        self.d = np.zeros((size, ns))
        self.c = np.zeros((size, ns), dtype=np.int8)
        self.used = 0


class _TimeLoop:
    """One run of an :class:`Integrator` (state, buffers, callbacks, failure).

    ``on_state(loop, step)``, if set, is called at the end of every step that filled a
    chunk of samples (``chunk_size`` samples, passed to ``on_chunk``): a step boundary at a
    sample number that is a multiple of the chunk size, the same in every run of the input,
    so that a restored run's chunks (and every product over a chunk's samples) are those
    of an uninterrupted run. The run layer writes restart files there
    (:mod:`planetflex.solve.snapshot`); a loop restored from one (:meth:`resume_at`)
    continues with the step after it.
    """

    step_path = "reference"
    #: left as a fresh loop has them when a loop is restored (sample buffers: a restart is
    #: taken right after they were flushed; the samples of earlier chunks: on disk)
    _snapshot_reset: tuple[str, ...] = ("chunk", "results", "on_chunk", "progress",
                                        "on_state", "outputs", "wall0")

    def __init__(self, ig: Integrator, t0: float, t_end: float, q0: FloatArray | None,
                 qd0: FloatArray | None, stop_angle: float | None,
                 on_chunk: ChunkCallback | None, progress: ProgressCallback | None) -> None:
        self.ig = ig
        s = ig.settings
        self.t0 = float(t0)
        self.n_steps = int(math.floor((float(t_end) - self.t0) / s.dt + 1e-9))
        if self.n_steps < 1:
            raise SimulationError(f"t_end = {t_end!r} must exceed t0 = {t0!r} by at least dt")
        n = ig.basis.n
        self.q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).copy()
        self.qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
        if self.q0.shape != (n,) or self.qd0.shape != (n,):
            raise SimulationError(f"q0 and qd0 must have shape ({n},)")
        self.stop_angle = stop_angle
        self.on_chunk = on_chunk
        self.progress = progress
        self.counters = WorkCounters()
        self.failure_message = ""
        self.failure_step: int | None = None
        self.failure_time: float | None = None
        self.rho = float("nan")
        self.rho_modes = 0
        self.results: list[IntegrationResult] = []
        self.outputs: tuple[FloatArray, FloatArray] | None = None
        self.max_res = 0.0
        self.max_pred = 0.0
        self.on_state: Callable[[_TimeLoop, int], None] | None = None
        #: keep the samples of every chunk for the result (False: they go to on_chunk only,
        #: and the result holds none: a run that streams its samples to disk)
        self.keep_samples = True
        self.next_step = 1
        self.resumed = False
        self.exit_code = 130                  # of an interrupt (StopRequested: its own)
        self._chunk_done = False

    def n_steps_for(self, t_end: float) -> int:
        """The number of steps from this loop's start to ``t_end``."""
        return int(math.floor((float(t_end) - self.t0) / self.ig.settings.dt + 1e-9))

    def resume_at(self, step: int, n_steps: int, stop_angle: float | None) -> None:
        """Continue a restored loop with step ``step + 1``, to ``n_steps`` or
        ``stop_angle`` (a longer run than the captured one's extends it)."""
        if n_steps < step:
            raise SimulationError(f"the run already has {step} steps, more than the "
                                  f"{n_steps} asked for")
        self.next_step = step + 1
        self.n_steps = n_steps
        self.stop_angle = stop_angle
        self.resumed = True

    def flush_samples(self) -> None:
        """Pass the samples taken so far to ``on_chunk`` (a restart file follows)."""
        self._flush()

    # ------------------------------------------------------------------ start
    def start(self, guard: bool = True) -> None:
        """Initial modal state, start forces, buffers, stability guard (``guard``: refuse
        to run above 1)."""
        ig, pb, s = self.ig, self.ig.problem, self.ig.settings
        n = ig.basis.n
        Phi = ig.basis.Phi
        M = np.asarray(pb.M, dtype=float)
        self.Phi = Phi
        self.phith = np.ascontiguousarray(Phi[pb.theta_index])
        if self.outputs is not None:          # the requested rows composed with the modes
            self.Oq = np.ascontiguousarray(np.asarray(self.outputs[0], dtype=float) @ Phi)
            self.Ov = np.ascontiguousarray(np.asarray(self.outputs[1], dtype=float) @ Phi)
        Fc = np.zeros(n) if pb.constant_force is None else np.asarray(pb.constant_force, float)
        self.gc = Phi.T @ Fc
        self.ce0 = ig.propagator.end_response(0)
        z0 = Phi.T @ (M @ self.q0)
        zd0 = Phi.T @ (M @ self.qd0)
        mesh = pb.mesh
        ns = int(mesh.n_slices) if mesh is not None else 0
        self.ns = ns
        w = int(mesh.width) if mesh is not None else 1
        self.st0 = SliceState.empty(ns, w)
        self.st1 = SliceState.empty(ns, w)
        self.qbuf = self.q0.copy()
        self.q_dofs = getattr(mesh, "q_dofs", None) if mesh is not None else None
        cp = EngagedCoupling(pb, ig.basis, ig.propagator, dt=s.dt, contact_loss=s.contact_loss,
                             load_tol=s.load_tol, max_load_iterations=s.max_load_iterations,
                             max_contact_iterations=s.max_contact_iterations,
                             max_deviation=s.max_deviation, verify_every=s.verify_pairs_every)
        self.cp = cp
        if mesh is not None:
            mesh.evaluate(float(self.q0[pb.theta_index]), self.qbuf, self.st0)
            self.counters.mesh_evaluations += 1
            cp.layout(self.st0)
        else:
            cp.layout(None)
        cp.setup(self.st0)
        rows = ig.rows
        # the stacked state Z = (X rows, u, f_start, f_end) of LinearPropagator.predict: the
        # modal force of the last step's end unknowns (the coupling writes it in place) and
        # the known forces Tin e_theta + F_c at the step's start and end
        self.Z = np.zeros((rows + 3, n))
        self.g_u = self.Z[rows]
        X0 = np.stack([z0, zd0])
        _, self.dtheta = cp.start_forces(X0, self.st0, self.g_u)
        self.Tin = float(pb.input_torque(self.t0))
        self.Z[rows + 1] = self.Z[rows + 2] = self.Tin * self.phith + self.gc
        self.Tin_known = (self.Tin, self.Tin)           # Tin of Z[rows + 1], Z[rows + 2]
        self.Z[:rows] = ig._initial_state(z0, zd0, self.g_u + self.Z[rows + 1])
        self.Xh = np.zeros((rows, n))
        self.work = np.zeros((rows, rows + 3, n))
        self.zp = np.zeros(n)
        self.theta0 = float(self.phith @ self.X[0])
        if s.stability_check or not guard:
            from planetflex.solve.stability import step_map_spectral_radius  # noqa: PLC0415
            self.rho, self.rho_modes = step_map_spectral_radius(self)
            if guard and self.rho > 1.0 + s.spectral_radius_tol:
                raise SimulationError(
                    f"the step map of {ig.scheme} has spectral radius {self.rho:.6g} > 1 at "
                    f"dt = {s.dt:g} s (on {self.rho_modes} engaged modes): the run would "
                    f"be unstable; reduce dt" + (" or use pim_hold = 'average'"
                                                 if s.pim_hold == "linear" else ""))

    # ------------------------------------------------------------------ stepping
    def execute(self) -> IntegrationResult:
        """Run the loop; return the (possibly partial) result."""
        s = self.ig.settings
        t = time.perf_counter()
        if not self.resumed:
            self.start()
            self.counters.setup_time = time.perf_counter() - t
        self.chunk = _Chunk(min(s.chunk_size, self.n_steps // s.output_every + 2),
                            self.ig.rows, self.ig.basis.n, self.ns)
        if not self.resumed:
            self._sample(self.t0, float(self.q0[self.ig.problem.theta_index]))
        status, message = 0, "reached t_end"
        wall0 = time.perf_counter()
        step = self.next_step - 1
        self.wall0 = wall0
        try:
            for step in range(self.next_step, self.n_steps + 1):
                t1 = self.t0 + step * s.dt
                theta_p = self._step(t1)
                if self._after_step(step, t1, theta_p):
                    status, message = 1, "reached stop_angle"
                    break
        except KeyboardInterrupt as exc:
            status = INTERRUPTED
            self.failure_message = str(exc) or "interrupted by the user"
            self.exit_code = getattr(exc, "exit_code", 130)
            self.failure_step = step
            self.failure_time = self.t0 + step * s.dt
            message = f"step {step} (t = {self.failure_time:.6g} s): {self.failure_message}"
        except (SimulationError, FloatingPointError, np.linalg.LinAlgError) as exc:
            status = -1
            self.failure_message = exc.args[0] if exc.args else str(exc)
            self.failure_step = step
            self.failure_time = self.t0 + step * s.dt
            message = f"step {step} (t = {self.failure_time:.6g} s): {self.failure_message}"
        self.counters.wall_time = time.perf_counter() - wall0
        self.counters.step_time = self.counters.wall_time - self.counters.output_time
        cp = self.cp
        c = self.counters
        c.factorizations, c.contact_iterations = cp.factorizations, cp.contact_iterations
        c.max_contact_iterations, c.load_iterations = (cp.max_contact_iterations_seen,
                                                       cp.load_iterations)
        c.coordinate_set_changes = cp.coordinate_set_changes
        c.held_slices = cp.held
        self._flush()
        return self._result(status, message)

    def _after_step(self, step: int, t1: float, theta_p: float) -> bool:
        """Bookkeeping after step ``step`` (prediction error, samples, progress); True if
        the run reached its stop angle."""
        s = self.ig.settings
        theta = self.cp.theta_end
        self.max_pred = max(self.max_pred, abs(theta - theta_p))
        self.counters.steps = step
        last = step == self.n_steps
        stop = self.stop_angle is not None and theta - self.theta0 >= self.stop_angle
        if step % s.output_every == 0 or last or stop:
            self._sample(t1, theta_p)
        if self.progress is not None and step % s.progress_every == 0:
            el = time.perf_counter() - self.wall0
            self.progress(Progress(step, t1, theta, float(self.phith @ self.X[1]),
                                   step / el if el > 0 else float("nan"),
                                   step / self.n_steps))
        if self._chunk_done and not (last or stop) and self.step_path == "reference":
            self._chunk_done = False          # (the compiled loop calls on_state itself)
            if self.on_state is not None:
                self.on_state(self, step)
        return stop

    @property
    def X(self) -> FloatArray:
        """The current modal state (rows, n)."""
        return self.Z[:self.ig.rows]

    def _step(self, t1: float) -> float:
        """Advance one step to ``t1``; return the predicted carrier angle used."""
        Tin1 = float(self.ig.problem.input_torque(t1))
        theta_p = self._step_predict(Tin1)
        self._step_mesh(theta_p)
        self._step_end(Tin1)
        return theta_p

    def _step_predict(self, Tin1: float) -> float:
        """First phase of a step: the known forces, the explicit part ``Xh`` and its
        projection on E; returns the predicted step-end carrier angle."""
        ig, cp = self.ig, self.cp
        rows = ig.rows
        Z = self.Z
        if self.Tin_known != (self.Tin, Tin1):  # known forces f_k, f_k+1 (usually unchanged)
            ts, te = self.Tin_known
            if ts != self.Tin:
                if te == self.Tin:
                    np.copyto(Z[rows + 1], Z[rows + 2])
                else:
                    np.add(self.Tin * self.phith, self.gc, out=Z[rows + 1])
            if te != Tin1:
                np.add(Tin1 * self.phith, self.gc, out=Z[rows + 2])
            self.Tin_known = (self.Tin, Tin1)
        ig.propagator.predict(Z, self.Xh, self.work)
        # predicted step-end angle: the explicit part plus the response to the previous
        # step's end forces (phi_theta . Ce g_u, = theta_end - theta_hat of that step)
        return cp.predict_theta(self.Xh) + self.dtheta

    def _step_mesh(self, theta_p: float) -> None:
        """Second phase: the mesh at the predicted angle and the engaged set for it."""
        mesh = self.ig.problem.mesh
        if mesh is not None:
            if self.q_dofs is None or len(self.q_dofs):
                zp = self.zp
                if self.ig.propagator.diagonal:
                    np.multiply(self.ce0, self.g_u, out=zp)
                else:
                    np.matmul(self.ce0, self.g_u, out=zp)
                zp += self.Xh[0]
                if self.q_dofs is None:
                    np.matmul(self.Phi, zp, out=self.qbuf)
                else:
                    self.qbuf[self.q_dofs] = self.Phi[self.q_dofs] @ zp
            mesh.evaluate(theta_p, self.qbuf, self.st1)
            self.counters.mesh_evaluations += 1
            self.cp.setup(self.st1)

    def _step_end(self, Tin1: float) -> None:
        """Last phase: the end forces and state, the residual, the events."""
        cp, s = self.cp, self.ig.settings
        cp.project_hat(self.Xh)
        X = self.Z[:self.ig.rows]             # the end state replaces the start (in Xh now)
        _, self.dtheta = cp.end_forces(self.st1, self.Xh, X, self.g_u)
        if not math.isfinite(_sum(X, axis=None)):
            raise SimulationError("the state is not finite (the run diverged)")
        res = cp.residual()
        if res > self.max_res:
            self.max_res = res
        if res > s.residual_tol:
            self.counters.residual_exceedances += 1
            if res > s.residual_limit:
                raise SimulationError(f"equation-of-motion residual {res:.3g} exceeds "
                                      f"residual_limit = {s.residual_limit:g}")
        sep, rea = cp.count_events()
        if sep or rea:
            self.counters.separations += sep
            self.counters.reattachments += rea
        self.st0, self.st1 = self.st1, self.st0
        self.Tin = Tin1

    # ------------------------------------------------------------------ outputs
    def _sample(self, t: float, theta_mesh: float) -> None:
        ch = self.chunk
        i = ch.used
        ch.t[i] = t
        ch.X[i] = self.X[:2]
        ch.theta[i] = theta_mesh
        ch.Tin[i] = self.Tin
        ch.TL[i] = self.cp.T_used
        self.cp.slice_outputs(self.st0, ch.f[i], ch.d[i], ch.c[i])
        ch.used += 1
        if ch.used == ch.t.size:
            self._flush()
            self.chunk = _Chunk(ch.t.size, self.ig.rows, self.ig.basis.n, self.ns)
            self._chunk_done = True

    def _flush(self) -> None:
        ch = self.chunk
        k = ch.used
        if k == 0:
            return
        t = time.perf_counter()
        try:
            self._flush_chunk(ch, k)
        finally:
            self.counters.output_time += time.perf_counter() - t

    def _flush_chunk(self, ch: _Chunk, k: int) -> None:
        if self.outputs is None:
            Phi = self.Phi
            q, qd, y, yd = ch.X[:k, 0] @ Phi.T, ch.X[:k, 1] @ Phi.T, None, None
        else:
            q = qd = np.zeros((k, 0))
            y, yd = ch.X[:k, 0] @ self.Oq.T, ch.X[:k, 1] @ self.Ov.T
        part = self._pack(0, "partial", ch.t[:k].copy(), q, qd, ch.theta[:k].copy(),
                          ch.Tin[:k].copy(), ch.TL[:k].copy(), ch.f[:k].copy(),
                          ch.d[:k].copy(), ch.c[:k].copy(), y, yd)
        if self.keep_samples:
            self.results.append(part)
        ch.used = 0
        if self.on_chunk is not None:
            self.on_chunk(part)

    def _pack(self, status: int, message: str, *arrays: Any) -> IntegrationResult:
        ig = self.ig
        t, q, qd, th, Tin, TL, f, d, c, y, yd = arrays
        return IntegrationResult(
            status=status, message=message, scheme=ig.scheme, t=t, q=q, qd=qd, theta_mesh=th,
            input_torque=Tin, load_torque=TL, slice_force=f, slice_deflection=d,
            contact=c.astype(np.int8), counters=self.counters, max_residual=self.max_res,
            max_theta_prediction_error=self.max_pred, spectral_radius=self.rho,
            stability_modes=self.rho_modes,
            constant_part="modal" if ig.diagonal else "dense",
            damping_defect=ig.basis.damping_defect, dt=ig.settings.dt,
            output_every=ig.settings.output_every, step=self.step_path, y=y, yd=yd)

    def _result(self, status: int, message: str) -> IntegrationResult:
        parts = self.results
        if not parts:                      # streamed (keep_samples = False): no samples here
            ch = _Chunk(0, self.ig.rows, self.ig.basis.n, self.ns)
            n0 = np.zeros((0, 0))
            y0 = n0 if self.outputs is not None else None
            return self._pack(status, message, ch.t, n0, n0, ch.theta, ch.Tin, ch.TL, ch.f,
                              ch.d, ch.c, y0, y0)
        names = ("t", "q", "qd", "theta_mesh", "input_torque", "load_torque", "slice_force",
                 "slice_deflection", "contact")
        arrays: list[FloatArray | None] = [np.concatenate([getattr(p, nm) for p in parts])
                                           for nm in names]
        for nm in ("y", "yd"):
            arrays.append(np.concatenate([getattr(p, nm) for p in parts])
                          if self.outputs is not None else None)
        return self._pack(status, message, *arrays)
