"""`planetflex validate [CONFIG] [--quick] [--only F,..] [--json] [--out DIR]`: every
comparison with the paper as one table (docs/validation.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from planetflex.cli.common import ConfigArg, get_config, output_folder, print_json
from planetflex.errors import PlanetflexError


class ValidationFailed(PlanetflexError):
    """A row disagrees with the paper and no stated reason covers it."""

    exit_code = 1


def _context(config: Path | None, quick: bool) -> Any:
    from planetflex.studies.cases import TABLE6
    from planetflex.validation.registry import TABLE6_CASES, Context, base_config

    cfg = base_config(get_config(config), quick)
    n = cfg.bearings.ring_holes
    scales = {name: c.ring_holes.scales(n) for name, c in TABLE6.items()
              if c.ring_holes is not None}
    cases = {name: TABLE6[name].apply(cfg) for name in TABLE6_CASES}
    return Context(cfg=cfg, quick=quick, cases=cases, scales=scales)


def register(app: typer.Typer) -> None:
    """Add ``validate`` to the app."""

    @app.command("validate")
    def validate(
        config: Path | None = ConfigArg,
        quick: bool = typer.Option(False, "--quick", help=(
            "coarse CI meshes and the static rows only (Table 2, Figs. 13/14, Tables 4/5, "
            "Fig. 18)")),
        only: str | None = typer.Option(None, "--only", help=(
            "comma list of families: table2, stiffness, table5, table4, fig18, fig17, fig24, "
            "fig19_27, fig28, fig29_35, table6")),
        out: Path = typer.Option(Path("results/validate"), "--out", help=(
            "output folder (report.md, validate.json)")),
        as_json: bool = typer.Option(False, "--json", help="one JSON object on stdout"),
    ) -> None:
        """Compare with the paper: every row with its source, value, difference, tolerance,
        verdict (agrees / differs: explained / paper inconsistent) and reason."""
        from planetflex.validation.registry import select

        families = select([s.strip() for s in only.split(",") if s.strip()] if only else None,
                          quick)
        ctx = _context(config, quick)
        with output_folder(out):
            _validate(ctx, families, out, as_json)


def _validate(ctx: Any, families: Any, out: Path, as_json: bool) -> None:
    import json

    from rich.console import Console

    from planetflex.atomic import write_text_atomic
    from planetflex.validation.registry import FAMILIES, run
    from planetflex.validation.registry import as_json as to_json
    from planetflex.validation.report import markdown

    err = Console(stderr=True)
    rows, seconds = run(ctx, families,
                        None if as_json else (lambda t: err.print(f"[bold]validate[/bold] {t}")))
    titles = {f.name: f.title for f in FAMILIES}
    obj = to_json(rows, seconds, ctx.quick)
    write_text_atomic(out / "report.md", markdown(rows, seconds, ctx.quick, titles))
    write_text_atomic(out / "validate.json", json.dumps(obj, indent=1) + "\n")
    if as_json:
        print_json(obj)
    else:
        _print(rows, out)
    bad = [r.item for r in rows if r.verdict == "differs: unexplained"]
    if bad:
        raise ValidationFailed(f"{len(bad)} row(s) differ from the paper without a stated "
                               f"reason: {', '.join(bad)}; see {out / 'report.md'}")


def _print(rows: Any, out: Path) -> None:
    from rich.console import Console
    from rich.table import Table

    colour = {"agrees": "green", "differs: explained": "yellow", "paper inconsistent": "cyan",
              "differs: unexplained": "red"}
    t = Table(title="planetflex validate: Tan et al. (2023)", show_lines=False)
    for col in ("item", "paper", "planetflex", "difference", "verdict", "start"):
        t.add_column(col, overflow="fold")
    for r in rows:
        t.add_row(r.item, r.paper, r.planetflex, r.difference,
                  f"[{colour[r.verdict]}]{r.verdict}[/]", r.start)
    con = Console()
    con.print(t)
    con.print(f"report: {out / 'report.md'}, {out / 'validate.json'}")
