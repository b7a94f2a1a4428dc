"""`planetflex modes`: natural frequencies and modes of the assembled system (issue 3), or
of one flexible component (``--component``, issue 5)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from planetflex.cli.common import ConfigArg, get_config, output_folder, print_json
from planetflex.errors import InputError, PlanetflexError


def _component(cfg: Any, component: str, count: int, json_out: bool,
               plot: Path | None = None) -> None:
    try:
        from planetflex.fe.report import component_modes
    except ImportError as exc:
        raise PlanetflexError("--component: the flexible-component report "
                              f"(planetflex.fe.report) is not available ({exc})") from None
    from planetflex.cli.run_cmd import with_fe_status
    from planetflex.fe.report import FullModel

    full = FullModel(cfg, component)  # type: ignore[arg-type]
    title = (f"{component}: condensed and full FE modes (the first call meshes the part and "
             "solves the full model, minutes; cached for later calls)")
    rep = with_fe_status(lambda: component_modes(cfg, component, count,  # type: ignore[arg-type]
                                                 model=full), title, json_out)
    out: dict[str, Any] = {"component": component, "fe_hz": rep["fe_hz"],
                           "cms_hz": rep["cms_hz"],
                           "difference_percent": rep.get("difference_percent"),
                           "boundary_conditions": rep.get("boundary_conditions")}
    if plot is not None:
        from planetflex.plots.fe_plots import write_mode_shapes, write_pin_deflection

        written = [str(p) for p in write_mode_shapes(rep, plot)]
        if component == "carrier":
            from planetflex.fe.report import pin_deflection

            pins = with_fe_status(lambda: pin_deflection(cfg, model=full), title, json_out)
            written.append(str(write_pin_deflection(pins,
                                                    Path(plot) / "carrier_pin_deflection.png")))
        out["plots"] = written
    if json_out:
        print_json(out)
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{component}: natural frequencies [Hz], condensed vs full FE "
                    f"({out['boundary_conditions']})")
    for col in ("mode", "FE", "CMS", "difference [%]"):
        t.add_column(col, justify="right")
    diff = out["difference_percent"] or [None] * len(out["fe_hz"])
    for i, (fe, cms, d) in enumerate(zip(out["fe_hz"], out["cms_hz"], diff, strict=False)):
        t.add_row(str(i + 1), f"{fe:.2f}", f"{cms:.2f}", "" if d is None else f"{d:.4f}")
    Console().print(t)


def register(app: typer.Typer) -> None:
    """Add ``modes`` to the app."""

    @app.command("modes")
    def modes(
        config: Path | None = ConfigArg,
        model: str | None = typer.Option(
            None, "--model", help="lpm, rm or rfcdm (default: solver.model); not for an explicit "
                                  "[lumped] input, which is its own model"),
        angle: float = typer.Option(0.0, "--angle", help="carrier angle theta_c [rad]"),
        count: int = typer.Option(20, "--count", help="number of modes to report (>= 1)"),
        json_out: bool = typer.Option(False, "--json", help="one JSON object on stdout"),
        plot: Path | None = typer.Option(None, "--plot",
                                         help="write mode-shape PNGs into this directory"),
        component: str | None = typer.Option(
            None, "--component", help="ring or carrier: condensed vs full FE frequencies"),
    ) -> None:
        """Natural frequencies (Hz) with mode family and multiplicity (Lin & Parker 1999,
        Eritenel & Parker 2009) at a carrier angle; undamped, rigid modes at 0 Hz."""
        if count < 1:
            raise InputError("--count", count, "must be an integer >= 1")
        if component is not None:
            if component not in ("ring", "carrier"):
                raise InputError("--component", component, "must be ring or carrier")
            cfg = get_config(config)
            with output_folder(plot):
                _component(cfg, component, count, json_out, plot)
            return
        cfg = get_config(config)
        with output_folder(plot):
            _modes(cfg, model, angle, count, json_out, plot)


def _modes(cfg: Any, model: str | None, angle: float, count: int, json_out: bool,
           plot: Path | None) -> None:
    """``modes`` of the assembled system once the input and output folder are checked."""
    from planetflex.solve.classify import classify
    from planetflex.solve.modal import modal_analysis

    if cfg.lumped is not None:
        if model is not None:
            raise InputError("--model", model, "the input is an explicit lumped model "
                             "([lumped]); it has no tooth geometry: omit --model")
        from planetflex.system.lumped import lumped_system
        system = lumped_system(cfg)
        name = "lumped"
    else:
        name = model if model is not None else cfg.solver.model
        if name not in ("lpm", "rm", "rfcdm"):
            raise InputError("--model", name, "must be lpm, rm or rfcdm")
        from planetflex.solve.driver import build_model
        system = build_model(cfg, name)
    res = modal_analysis(system, angle)
    classes = classify(system, res)
    m = min(count, res.count)
    freqs = [float(f) for f in res.frequencies_hz[:m]]
    kinds = [c.kind for c in classes[:m]]
    mult = [c.multiplicity for c in classes[:m]]
    written: list[Path] = []
    if plot is not None:
        from planetflex.plots.modes_plots import write_mode_pictures
        written = write_mode_pictures(system, res, plot, m, classes)
    if json_out:
        print_json({"model": name, "theta_c": angle, "dofs": system.n,
                    "active_slices": res.active_slices, "rigid_modes": res.rigid_modes,
                    "frequencies_hz": freqs, "mode_types": kinds, "multiplicities": mult,
                    "plots": [str(p) for p in written]})
        return
    from rich.console import Console
    from rich.table import Table

    title = (f"{name}: natural frequencies at theta_c = {angle:.6g} rad "
             f"({system.n} DOFs, {res.rigid_modes} rigid mode(s)"
             + (f", {res.active_slices} active mesh slices" if system.mesh else "") + ")")
    t = Table(title=title)
    t.add_column("mode", justify="right")
    t.add_column("frequency [Hz]", justify="right")
    t.add_column("type")
    t.add_column("multiplicity", justify="right")
    for i in range(m):
        t.add_row(str(i + 1), f"{freqs[i]:.3f}", kinds[i], str(mult[i]))
    con = Console()
    con.print(t)
    if written:
        con.print(f"wrote {len(written)} mode pictures to {plot}")
