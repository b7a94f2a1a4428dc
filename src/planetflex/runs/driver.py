"""Analyses from a configuration: quasi-static sweep and time-domain dynamics (DESIGN.md 3.6).

The run layer (issue 12): ``run_quasistatic(cfg)`` (:mod:`planetflex.runs.statics`) and
``run_dynamics(cfg)`` build the model variant, check it, integrate
(:mod:`planetflex.solve.integrate`), make the results Dataset of docs/results.md
(:mod:`planetflex.results.dataset`) and, with an output folder, save it as it goes
(:class:`planetflex.runs.partial.PartialSave`). Nothing here draws or prints; callers pass
progress callbacks.
"""

from __future__ import annotations

import contextlib
import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from planetflex.config import Config
from planetflex.errors import InputError, SimulationError
from planetflex.gearmesh.model import GearMeshModel
from planetflex.gears.backlash import stage_backlash
from planetflex.results.dataset import build_dataset
from planetflex.runs.analysis import (
    Clock,
    OutputRows,
    Progress,
    build_model,
    drive_flank,
    output_maps,
    output_rows,
    resample_mesh,
    result_attrs,
    run_span,
)
from planetflex.runs.partial import PartialSave
from planetflex.runs.restart import (
    CHECKPOINT,
    INPUT,
    Checkpoint,
    Checkpointer,
    check_resumable,
    input_hash,
    read_checkpoint,
    stop_on_signals,
)
from planetflex.runs.statics import (
    quasistatic_sampling_warning,
    quasistatic_start,
    run_quasistatic,
)
from planetflex.solve.integrator import Integrator, IntegratorSettings
from planetflex.solve.timestep import TimeStepCheck, check_time_step
from planetflex.system.assembly import SystemModel
from planetflex.system.loads import load_law, torque_profile

#: the analyses of this module and of :mod:`planetflex.runs.statics` (its callers' one import)
__all__ = ["TimeStepCheck", "build_model", "check_time_step", "dataset_from_integration",
           "make_integrator", "output_maps", "output_rows", "quasistatic_sampling_warning",
           "quasistatic_start", "resume_dynamics", "run_dynamics", "run_quasistatic",
           "settle_time"]


#: ``solver.step = "auto"`` compiles the time step for runs of at least this many steps: the
#: compile (about a core-minute on the shared host, in every process) then pays for itself
#: (the compiled step saves 0.2-0.5 ms per step there; docs/performance.md)
AUTO_COMPILED_STEPS = 200_000


def step_path(setting: str, steps: float) -> str:
    """The time step a run of about ``steps`` steps uses: ``solver.step`` (``compiled``,
    ``reference``; ``auto``: compiled from :data:`AUTO_COMPILED_STEPS` steps on)."""
    if setting == "auto":
        return "compiled" if steps >= AUTO_COMPILED_STEPS else "reference"
    return setting


#: start-up from rest excluded from the run summary unless solver.settle_time says otherwise [s]
SETTLE_FROM_REST = 0.1


def settle_time(cfg: Config) -> float:
    """The start-up the run summary skips: ``solver.settle_time``, else 0.1 s from rest (the
    reference stage's start-up waves have died out by then) after the torque ramp
    (``loads.ramp_time``), and the ramp alone from the quasi-static start."""
    if cfg.solver.settle_time is not None:
        return float(cfg.solver.settle_time)
    ramp = cfg.loads.ramp_time
    return ramp + (SETTLE_FROM_REST if cfg.solver.start == "rest" else 0.0)


def make_integrator(problem: Any, cfg: Config, integrator: str | None = None,
                    **overrides: Any) -> Integrator:
    """The integrator of ``integrator`` (default ``solver.integrator``): ``pim``, ``newmark``
    (average acceleration, alpha = 0 whatever ``solver.hht_alpha`` says) or ``hht``
    (``solver.hht_alpha``, default -0.05); settings from ``[solver]`` and ``[output]``,
    ``overrides`` win (:func:`planetflex.solve.integrate.create`)."""
    from planetflex.solve.integrate import create

    scheme = integrator or cfg.solver.integrator
    settings = IntegratorSettings.from_config(cfg.solver, cfg.output, **overrides)
    return create(problem, scheme, settings,
                  key="--integrator" if integrator else "solver.integrator")


def run_dynamics(cfg: Config, model: str | None = None, *, profile: str | None = None,
                 duration: float | None = None, revolutions: float | None = None,
                 integrator: str | None = None, out_dir: Path | None = None,
                 progress: Progress | None = None, system: SystemModel | None = None,
                 ring: str | None = None, carrier: str | None = None) -> xr.Dataset:
    """Time-domain dynamics (paper Eq. 34) from rest or from the quasi-static state.

    On failure the samples computed so far are returned in the Dataset with
    ``status = "failed"`` and the message naming step, time and cause (and, with
    ``out_dir``, written to disk before the error propagates to the caller). The dense
    linear algebra runs on one BLAS thread (numpy's and scipy's two OpenBLAS pools fight
    over the cores otherwise).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        clock = Clock()
        run = _prepare(cfg, model, profile, duration, revolutions, integrator, system, ring,
                       carrier, clock)
        return _integrate(run, out_dir, progress, clock)


@dataclass
class _Run:
    """A run built and checked, ready to integrate (:func:`_prepare`)."""

    cfg: Config
    name: str
    scheme: str
    system: SystemModel
    ig: Integrator
    t_end: float
    stop_angle: float | None
    time_step: TimeStepCheck
    q0: np.ndarray | None
    qd0: np.ndarray | None


def _prepare(cfg: Config, model: str | None, profile: str | None, duration: float | None,
             revolutions: float | None, integrator: str | None, system: SystemModel | None,
             ring: str | None, carrier: str | None, clock: Clock, start: bool = True) -> _Run:
    """Build (unless ``system`` is given), compile, check the time step, set up the
    integrator and the start state, each a stage of ``clock``."""
    from planetflex.solve.steploop import precompile

    name = model or cfg.solver.model
    system = system if system is not None else build_model(cfg, name, ring, carrier)
    clock.mark("build")
    t_end, stop_angle, expected = run_span(cfg, duration, revolutions)
    step = step_path(cfg.solver.step, expected / cfg.solver.dt)
    # the mesh evaluation and (compiled step) the time step compiled now, as a stage of
    # its own (numba, in memory once per process: docs/ARCHITECTURE.md)
    precompile(2 if cfg.solver.coast_flanks else 1, background=False,
               step=step == "compiled")
    clock.mark("compile")
    zs, zr = cfg.gears.sun.teeth, cfg.gears.ring.teeth
    problem = system.problem(torque_profile(cfg.loads, profile), load_law(cfg.loads, zs, zr))
    checked = check_time_step(system, cfg.solver.dt, cfg.solver.max_omega_dt)
    clock.mark("time_step_check")
    ig = make_integrator(problem, cfg, integrator, step=step)
    clock.mark("modes")
    q0 = qd0 = None
    if cfg.solver.start == "quasistatic" and start:   # (a resumed run restores its state)
        q0, qd0 = quasistatic_start(system, cfg, profile)
    clock.mark("start_state")
    return _Run(cfg, name, integrator or cfg.solver.integrator, system, ig, t_end, stop_angle,
                checked, q0, qd0)


def _integrate(run: _Run, out_dir: Path | None, progress: Progress | None,
               clock: Clock, resume: Checkpoint | None = None) -> xr.Dataset:
    """Integrate ``run``, each chunk of samples made a Dataset once (and with ``out_dir``
    written once, :class:`PartialSave`, streamed: no sample is kept in memory, and restart
    files written, :mod:`planetflex.runs.restart`); only the reported rows of q and q' are
    formed. ``resume``: continue from that restart file (``out_dir`` its folder)."""
    from planetflex.solve.integrator import IntegrationFailure

    cfg, system = run.cfg, run.system
    rows = output_rows(system, cfg)
    resampler = copy.deepcopy(drive_flank(system.mesh, run.name, "time-domain tooth loads")[0])
    saver = PartialSave(out_dir, cfg.output.save_every, level=cfg.output.compression,
                        chunk=run.ig.settings.chunk_size, precision=cfg.output.precision,
                        resume=resume.meta if resume is not None else None)

    def on_progress(p: Any) -> None:
        if progress is not None:
            frac = p.fraction
            if run.stop_angle is not None:
                frac = max(frac, p.theta_c / run.stop_angle)
            progress({"t": p.t, "theta_c": p.theta_c, "omega_c": p.omega_c,
                      "steps_per_second": p.steps_per_second, "fraction": min(frac, 1.0)})

    def on_chunk(chunk: Any) -> None:
        if chunk.t.size:
            saver.add(dataset_from_integration(system, cfg, chunk, run.name, run.scheme,
                                               rows=rows, drive=resampler,
                                               gaps=resampler.has_gaps))

    ck = _checkpointer(run, out_dir, saver)
    loops: list[Any] = []

    def prepare(loop: Any) -> None:
        loops.append(loop)
        if ck is not None:
            loop.on_state = ck
            loop.keep_samples = False
        if resume is not None:
            loop.start()
            resume.restore_into(loop)          # (on_state stays: _snapshot_reset)
            loop.resume_at(int(resume.meta["step"]), loop.n_steps_for(run.t_end),
                           run.stop_angle)

    failure: SimulationError | None = None
    res: Any
    try:
        with stop_on_signals(ck) if ck is not None else contextlib.nullcontext():
            res = run.ig.run(run.t_end, q0=run.q0, qd0=run.qd0, stop_angle=run.stop_angle,
                             progress=on_progress, on_chunk=on_chunk,
                             outputs=(rows.Rq, rows.Rv), prepare=prepare)
    except IntegrationFailure as exc:
        failure = exc
        res = exc.result
        if res is None:
            raise
    if ck is not None and loops and failure is None:   # a finished run can be extended
        ck.meta["complete"] = True
        ck.write(loops[0], res.counters.steps)
    clock.mark("integrate")
    return _finish(run, res, failure, saver, clock)


def _checkpointer(run: _Run, out_dir: Path | None, saver: PartialSave) -> Checkpointer | None:
    """The restart-file writer of a run with an output folder (None without one, or with
    ``output.checkpoint_every = 0``); writes ``OUT/input.toml``."""
    cfg = run.cfg
    if out_dir is None or cfg.output.checkpoint_every <= 0:
        return None
    from planetflex.atomic import write_text_atomic
    from planetflex.config.io import config_to_toml

    text = config_to_toml(cfg)
    write_text_atomic(Path(out_dir) / INPUT, text)
    meta = {"input_sha256": input_hash(text, cfg), "model": run.name,
            "integrator": run.scheme, "t_end": run.t_end, "stop_angle": run.stop_angle}
    return Checkpointer(Path(out_dir), cfg.output.checkpoint_every, meta, saver.save_all)


def _finish(run: _Run, res: Any, failure: SimulationError | None, saver: PartialSave,
            clock: Clock) -> xr.Dataset:
    """The joined Dataset with the run's attributes and ``timings`` (with an output folder:
    ``results.nc`` written from the chunk files and opened lazily, so that no step of a
    long run holds all its samples); the failure re-raised (an interrupt naming where the
    samples are)."""
    from planetflex.solve.integrator import IntegrationInterrupted

    cfg = run.cfg
    c = res.counters              # the integration itemised (the rest: building the loop)
    total = clock.times.pop("integrate")
    clock.times["compile"] += c.compile_time
    clock.times.update(start=c.setup_time, steps=c.step_time, results=c.output_time)
    clock.times["other"] = total - c.setup_time - c.compile_time - c.step_time - c.output_time
    interrupted = isinstance(failure, IntegrationInterrupted)
    attrs = run_attrs(cfg, run.system, res, run.name, run.scheme)
    attrs.update(omega_dt_max=run.time_step.omega_dt, settle_time=settle_time(cfg),
                 start=cfg.solver.start, ramp_time=cfg.loads.ramp_time)
    if failure is not None:
        attrs.update(status="interrupted" if interrupted else "failed",
                     message=str(failure))
    warn = run.time_step.warning(cfg.solver.dt)
    if saver.writer is None:
        ds = saver.joined()
        ds.attrs.update(attrs)
        coast = coast_contact_warning(ds)
    else:
        saver.save(force=True)
        from planetflex.results.io import open_partial

        with open_partial(saver.writer.path) as lazy:
            coast = coast_contact_warning(lazy) if lazy is not None else ""
    attrs["warnings"] = "\n".join(w for w in (warn, coast) if w)   # one per line
    clock.mark("join")
    attrs["timings"] = clock.json()
    if saver.writer is None:
        ds.attrs.update(attrs)
    else:
        path = saver.finalize(str(attrs["status"]), str(attrs["message"]), attrs=attrs)
        clock.mark("write")
        attrs["timings"] = clock.json()
        from planetflex.results.io import open_lazy

        ds = open_lazy(path) if path is not None else xr.Dataset(attrs=attrs)
        ds.attrs.update(attrs)
        if failure is not None and interrupted:
            err = IntegrationInterrupted(
                f"{failure.args[0] if failure.args else failure}; the samples so far are "
                f"in {path} (status interrupted)", None, None, res)
            err.exit_code = getattr(failure, "exit_code", 130)
            raise err from failure
    if failure is not None:
        raise failure
    return ds


def resume_dynamics(out_dir: Path, *, duration: float | None = None,
                    revolutions: float | None = None, progress: Progress | None = None
                    ) -> xr.Dataset:
    """Continue the run whose restart file is ``out_dir/checkpoint.npz`` (module
    docstring of :mod:`planetflex.runs.restart`), to its own end or, with ``duration`` /
    ``revolutions``, further (a finished run is extended). Refuses (InputError) when
    ``out_dir/input.toml`` or the package version differ from the run's."""
    from threadpoolctl import threadpool_limits

    from planetflex.config import load_config

    out_dir = Path(out_dir)
    ck = read_checkpoint(out_dir / CHECKPOINT)
    meta = ck.meta
    try:
        text = (out_dir / INPUT).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(INPUT, str(out_dir / INPUT), f"cannot be read ({exc.strerror}): the "
                         f"run's input is needed to resume it") from None
    cfg = load_config(out_dir / INPUT)
    check_resumable(meta, text, cfg, out_dir)
    if duration is None and revolutions is None:
        if meta.get("complete"):
            raise InputError("--duration", None, "the run is complete: give --duration or "
                             "--revolutions (more than the run's) to extend it")
        t_end, stop = float(meta["t_end"]), meta["stop_angle"]
        duration = None if stop is not None else t_end
        revolutions = None if stop is None else float(stop) / (2.0 * math.pi)
    with threadpool_limits(limits=1, user_api="blas"):
        clock = Clock()
        run = _prepare(cfg, str(meta["model"]), None, duration, revolutions,
                       str(meta["integrator"]), None, None, None, clock, start=False)
        return _integrate(run, out_dir, progress, clock, resume=ck)


#: coast flanks with less backlash than this [m] get a warning (docs/model.md)
TIGHT_BACKLASH = 5e-6


def coast_contact_warning(ds: xr.Dataset) -> str:
    """A one-line warning if the drive flanks separated by more than the backlash (where the
    coast flanks would touch, which the model does not include), or if coast flanks run with
    almost no backlash; empty otherwise."""
    if "coast_mesh_load" in ds and "backlash" in ds:
        jb = ds.backlash.values
        if float(np.min(jb)) < TIGHT_BACKLASH:
            tight = f"{1e6 * float(np.min(jb)):.2f}".replace("-0.00", "0.00")
            return (f"coast flanks with {tight} um of backlash: both flanks "
                    f"of a tooth can sit at contact together, and the contact iteration then "
                    f"gives single-step force spikes; set gears.*.tooth_thickness_allowance to "
                    f"the real allowances (>= {1e6 * TIGHT_BACKLASH:g} um of backlash)")
        return ""
    if "coast_contact" not in ds or not int(ds.coast_contact.sum()):
        return ""
    n = int(ds.coast_contact.any(("planet", "mesh")).sum())
    jb = [f"{1e6 * v:.2f}".replace("-0.00", "0.00") for v in ds.backlash.values]
    where = ""
    if "slice_deflection" in ds and "slice_stiffness" in ds:
        # the largest drive-flank gap of an in-window slice, and the slices that open
        d = np.where(ds.slice_stiffness.values > 0, ds.slice_deflection.values, 0.0)
        from planetflex.results.metrics import settled_window

        window = settled_window(ds)
        late = ds.time.values >= window[0] if window is not None else None
        gaps = []
        for m, name in enumerate(("sun-planet", "ring-planet")):
            dm = d[:, :, m]
            gap = float(max(0.0, -dm.min())) if dm.size else 0.0
            if gap > 0:
                opened = np.flatnonzero((dm < -float(ds.backlash.values[m])).any(axis=(0, 1, 2)))
                sl = (f"slice {opened[0] + 1}" if opened.size == 1 else
                      f"slices {opened[0] + 1}-{opened[-1] + 1}") if opened.size else ""
                txt = f"{name} {1e6 * gap:.2f} um" + (f" ({sl} of {dm.shape[-1]})"
                                                       if sl else "")
                if late is not None:
                    txt += f", {1e6 * max(0.0, -float(dm[late].min())):.2f} um after it"
                gaps.append(txt)
        if gaps:
            where = "; largest gap " + "; ".join(gaps)
            if window is not None:
                where = (f"; largest gap, and after the start-up (t >= {window[0]:g} s): "
                         + "; ".join(gaps))
    return (f"the drive flanks separated by more than the backlash (sun-planet {jb[0]} um, "
            f"ring-planet {jb[1]} um; set gears.*.tooth_thickness_allowance for the real "
            f"one) at {n} samples{where}: the coast flanks would touch, which is not modelled "
            f"(solver.coast_flanks = true models them)")


def run_attrs(cfg: Config, system: SystemModel, res: Any, model: str, scheme: str
              ) -> dict[str, Any]:
    """The attributes of a dynamics result from the integration result ``res``."""
    return result_attrs(cfg, system, model, analysis="dynamics", integrator=scheme, dt=res.dt,
                  output_every=res.output_every,
                  status="completed" if res.status >= 0 else "failed", message=res.message,
                  max_residual=res.max_residual, spectral_radius=res.spectral_radius,
                  steps=res.counters.steps, wall_time=res.counters.wall_time,
                  steps_per_second=res.counters.steps_per_second,
                  separations=res.counters.separations, step=res.step,
                  compiled_steps=res.counters.compiled_steps,
                  step_exits=res.counters.step_exits)


def dataset_from_integration(system: SystemModel, cfg: Config, res: Any, model: str,
                             scheme: str, rows: OutputRows | None = None,
                             drive: GearMeshModel | None = None,
                             gaps: bool | None = None) -> xr.Dataset:
    """Results Dataset of an integration result (recomputes slice k, u, teeth at samples).

    ``res`` carries the sampled rows of ``rows`` (``res.y``, ``res.yd``: a run with
    ``outputs=(rows.Rq, rows.Rv)``) or full q and q'. ``drive``: the drive-flank mesh model
    to re-evaluate (default: the system's; a run in progress passes a copy, so that its
    own mesh state is not moved). ``gaps``: write ``slice_gap`` (default: if any sampled
    gap is non-zero; a run's chunks pass the mesh model's ``has_gaps``, so that every
    chunk has the same variables)."""
    own, nd = drive_flank(system.mesh, model, "time-domain tooth loads")
    drive = drive if drive is not None else own
    rows = rows if rows is not None else output_rows(system, cfg)
    if res.y is not None:
        y, yd = res.y, res.yd
        q_mesh = rows.q_for_mesh(y)
    else:
        y, yd, q_mesh = res.q @ rows.Rq.T, res.qd @ rows.Rv.T, res.q
    e = drive.engagement
    samp = resample_mesh(drive, res.theta_mesh, q_mesh)
    shape = (e.geometry.planets, 2, e.slots, e.slices)
    delta = np.nan_to_num(res.slice_deflection[:, :nd], nan=0.0)
    return build_dataset(
        sample_dim="time", samples=res.t, y=y, yd=yd, theta_c=rows.theta(y),
        maps=output_maps(system, cfg), slice_shape=shape, slice_force=res.slice_force[:, :nd],
        slice_k=samp.k, slice_delta=delta, slice_window=samp.window, positions=samp.u,
        teeth=samp.teeth, slice_z=e.z,
        slice_gap=samp.gap if (samp.gap.any() if gaps is None else gaps) else None,
        input_torque=res.input_torque,
        load_torque=res.load_torque, backlash=stage_backlash(e.geometry),
        coast_force=res.slice_force[:, nd:] if res.slice_force.shape[1] > nd else None,
        attrs=run_attrs(cfg, system, res, model, scheme))
