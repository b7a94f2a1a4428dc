"""`planetflex run`: time-domain dynamics, results.nc, plots and a summary."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from planetflex.cli.common import (
    CarrierOpt,
    ConfigArg,
    RingOpt,
    get_config,
    output_folder,
    print_json,
    variant_overrides,
)

#: summary keys that are ratios (no unit), matched before the units by name below
_DIMENSIONLESS = ("kgamma", "khbeta", "load_sharing", "factor", "ratio", "samples",
                  "residual", "radius", "omega_dt", "steps", "separation")
_UNITS = (("_hz", "Hz"), ("rms_ueq", "m"), ("te_peak", "rad"), ("amplitude", "N"),
          ("speed", "rad/s"), ("load", "N"), ("time", "s"), ("theta", "rad"))


def summary_unit(key: str) -> str:
    """The unit of a summary key for the table (``""`` for dimensionless factors such as the
    face load factor KHbeta and the load-sharing coefficient)."""
    if any(d in key for d in _DIMENSIONLESS):
        return ""
    return next((u for name, u in _UNITS if name in key), "")


def print_summary(data: dict[str, Any], title: str) -> None:
    """A readable table of :func:`planetflex.results.metrics.run_summary`."""
    from rich.console import Console
    from rich.table import Table

    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    for k, v in data.items():
        unit = summary_unit(k)
        if isinstance(v, float):
            txt = f"{v:.6g}"
        else:
            txt = str(v)
        t.add_row(k.replace("_", " ") + (f" ({unit})" if unit else ""), txt)
    Console().print(t)


def _plots(ds: Any, out: Path) -> list[Path]:
    try:
        from planetflex.plots.run_plots import plot_all
    except ImportError:
        return []
    paths: list[Path] = plot_all(ds, out)
    return paths


def build_with_status(cfg: Any, model: str | None, quiet: bool,
                      build: Callable[[], Any] | None = None) -> Any:
    """Build the model variant (or call ``build``), with a spinner, the build stage and the
    elapsed time while the flexible parts are built (the first RFCDM run meshes and
    condenses the ring and carrier: minutes; later runs read the cache)."""
    from planetflex.runs.driver import build_model

    name = model or cfg.solver.model
    work = build if build is not None else (lambda: build_model(cfg, name))
    if quiet or name == "lpm":
        return work()
    return with_fe_status(work, "building the model (the first run meshes the ring and "
                                "carrier and condenses the flexible ones, cached for later "
                                "runs)")


def with_fe_status(work: Callable[[], Any], title: str, quiet: bool = False) -> Any:
    """Call ``work`` under a spinner that shows the FE stage it is in (the messages of the
    ``planetflex.fe`` logger) and the elapsed time; FE warnings (a corrupted cache entry
    rebuilt) are printed above it."""
    import logging

    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    if quiet:
        return work()
    head = title.split(" (")[0]
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                  transient=True) as bar:
        task = bar.add_task(title)

        class _Stage(logging.Handler):
            def emit(self, record: logging.LogRecord) -> None:
                if record.levelno >= logging.WARNING:
                    bar.console.print(f"warning: {record.getMessage()}", markup=False)
                    return
                bar.update(task, description=f"{head}: {record.getMessage()}")

        fe_log = logging.getLogger("planetflex.fe")
        handler, level = _Stage(), fe_log.level
        fe_log.addHandler(handler)
        fe_log.setLevel(logging.INFO)
        try:
            return work()
        finally:
            fe_log.removeHandler(handler)
            fe_log.setLevel(level)


def run_options(duration: float | None, revolutions: float | None, model: str | None,
                profile: str | None, integrator: str | None
                ) -> tuple[dict[str, tuple[str, Any]], tuple[str, ...]]:
    """The command-line options of ``run`` as configuration keys (validated as the input
    file is) and the file keys they replace; refuses ``--duration`` with ``--revolutions``."""
    from planetflex.errors import InputError

    if duration is not None and revolutions is not None:
        raise InputError("--duration", duration, "give --duration or --revolutions, not both "
                         "(--revolutions would override --duration)")
    options: dict[str, tuple[str, Any]] = {
        "--model": ("solver.model", model), "--profile": ("loads.profile", profile),
        "--integrator": ("solver.integrator", integrator),
        "--duration": ("solver.duration", duration),
        "--revolutions": ("solver.revolutions", revolutions)}
    drop: tuple[str, ...] = ()
    if duration is not None:
        drop = ("solver.revolutions",)        # --duration replaces the file's revolutions
    if revolutions is not None:
        drop = ("solver.duration",)
    return options, drop


def register(app: typer.Typer) -> None:
    """Add ``run`` to the app."""

    @app.command("run")
    def run(
        config: Path | None = ConfigArg,
        model: str | None = typer.Option(None, "--model", help="rfcdm | rm"),
        ring: str | None = RingOpt,
        carrier: str | None = CarrierOpt,
        profile: str | None = typer.Option(None, "--profile",
                                           help="constant | dip | drop | custom | file"),
        duration: float | None = typer.Option(None, "--duration", help="simulated time [s]"),
        revolutions: float | None = typer.Option(None, "--revolutions",
                                                 help="carrier revolutions instead"),
        integrator: str | None = typer.Option(None, "--integrator", help="pim | newmark | hht"),
        out: Path = typer.Option(Path("results"), "--out", help="output folder"),
        no_plots: bool = typer.Option(False, "--no-plots", help="skip the PNG figures"),
        as_json: bool = typer.Option(False, "--json", help="summary as one JSON object"),
    ) -> None:
        """Time-domain dynamics under the input torque profile (paper Eq. 34)."""
        from planetflex.runs.preflight import model_name, refuse_lumped

        options, drop = run_options(duration, revolutions, model, profile, integrator)
        variant = variant_overrides(None, ring, carrier)
        cfg = get_config(config, variant or None, options=options, drop=drop)
        refuse_lumped(cfg, "run")
        model_name(cfg, model)
        with output_folder(out):
            _run(cfg, out, no_plots, as_json)


def _run(cfg: Any, out: Path, no_plots: bool, as_json: bool) -> None:
    """``run`` once its input and output folder are checked."""
    import time

    from planetflex.runs.driver import run_dynamics
    from planetflex.runs.preflight import preflight
    from planetflex.solve.steploop import precompile
    from planetflex.version import STARTED

    clock = {"imports": time.perf_counter() - STARTED}
    t = time.perf_counter()        # the mesh kernel, which the preflight evaluates already
    precompile(2 if cfg.solver.coast_flanks else 1, background=False, step=False)
    clock["compile"] = time.perf_counter() - t
    t = time.perf_counter()
    report = build_with_status(cfg, None, as_json, build=lambda: preflight(
        cfg, "run", build_fe=True, start_integrator=False))
    clock["build"] = time.perf_counter() - t
    integrate_and_report(cfg, out, no_plots, as_json, clock, lambda progress: run_dynamics(
        cfg, out_dir=out, progress=progress, system=report.system))


def integrate_and_report(cfg: Any, out: Path, no_plots: bool, as_json: bool,
                         clock: dict[str, float], integrate: Callable[[Any], Any]) -> None:
    """Call ``integrate(progress)`` (a dynamics run writing ``out/results.nc``) under a
    progress bar, then the plots and the summary table (or ``--json``); an interrupted run
    exits with its code (130 Ctrl-C, 143 SIGTERM) after saying where its samples are."""
    import json

    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from planetflex.results.metrics import run_summary
    from planetflex.solve.integrator import IntegrationInterrupted

    with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                  TextColumn("{task.percentage:>5.1f}%"),
                  TextColumn("{task.fields[info]}"), TimeRemainingColumn(),
                  disable=as_json, transient=False) as bar:
        task = bar.add_task("dynamics", total=1.0, info="")

        def progress(p: dict[str, float]) -> None:
            info = (f"t = {p['t']:.4f} s  theta_c = {p['theta_c']:.4f} rad "
                    f"({p['theta_c'] / (2 * math.pi):.3f} rev)  "
                    f"{p['steps_per_second']:.0f} steps/s")
            bar.update(task, completed=p["fraction"], info=info)

        try:
            ds = integrate(progress)
        except IntegrationInterrupted as exc:        # Ctrl-C: say where the samples are
            bar.stop()
            typer.echo(f"planetflex: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        bar.update(task, completed=1.0)
    path = out / "results.nc"                  # written by run_dynamics (from its chunks)
    pngs = [] if no_plots else _plots(ds, out)
    data = run_summary(ds)
    data["results"] = str(path)
    data["plots"] = [str(p) for p in pngs]
    stages = {k: v for k, v in json.loads(str(ds.attrs.get("timings", "{}"))).items()
              if k != "build"}
    stages["compile"] = stages.get("compile", 0.0) + clock.pop("compile", 0.0)
    data["timings"] = {k: round(v, 3) for k, v in {**clock, **stages}.items()}
    if as_json:
        print_json(data)
        return
    data.pop("timings")
    plots = data.pop("plots")
    warning = data.pop("warnings", [])
    print_summary(data, f"run - {cfg.title}")
    for line in warning:
        typer.echo(f"warning: {line}", err=True)
    typer.echo(f"wrote {path} and {len(plots)} plots in {out}")
