"""`planetflex resume DIR`: continue a killed or stopped run from its restart file."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``resume`` to the app."""

    @app.command("resume")
    def resume(
        out: Path = typer.Argument(..., help="the --out folder of the run"),
        duration: float | None = typer.Option(None, "--duration",
                                              help="extend the run to this simulated time [s]"),
        revolutions: float | None = typer.Option(None, "--revolutions",
                                                 help="extend the run to this many carrier "
                                                      "revolutions"),
        no_plots: bool = typer.Option(False, "--no-plots", help="skip the PNG figures"),
        as_json: bool = typer.Option(False, "--json", help="summary as one JSON object"),
    ) -> None:
        """Continue the run in DIR from its last restart file (DIR/checkpoint.npz, written
        every output.checkpoint_every seconds and at SIGTERM/SIGINT) with DIR/input.toml;
        the results equal an uninterrupted run's. A finished run is extended with
        --duration or --revolutions."""
        import time

        from planetflex.cli.common import output_folder
        from planetflex.cli.run_cmd import integrate_and_report, run_options
        from planetflex.config import load_config
        from planetflex.errors import InputError
        from planetflex.runs.driver import resume_dynamics
        from planetflex.runs.restart import CHECKPOINT, INPUT, read_checkpoint
        from planetflex.version import STARTED

        run_options(duration, revolutions, None, None, None)     # refuses both at once
        for flag, value in (("--duration", duration), ("--revolutions", revolutions)):
            if value is not None and not value > 0:
                raise InputError(flag, value, "must be > 0")
        if not (out / CHECKPOINT).is_file():
            read_checkpoint(out / CHECKPOINT, state=False)        # the one-line error
        if not (out / INPUT).is_file():
            raise InputError("DIR", str(out), f"holds no {INPUT} (the run's input)")
        cfg = load_config(out / INPUT)
        clock = {"imports": time.perf_counter() - STARTED}
        with output_folder(out):
            integrate_and_report(cfg, out, no_plots, as_json, clock,
                                 lambda progress: resume_dynamics(
                                     out, duration=duration, revolutions=revolutions,
                                     progress=progress))
