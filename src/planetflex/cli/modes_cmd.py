"""`planetflex modes`: natural frequencies and modes of the assembled system (issue 3), or
of one flexible component (``--component``, issue 5)."""

from __future__ import annotations

import math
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


def _system(cfg: Any, model: str | None, ring: str | None, carrier: str | None,
            config: Path | None) -> tuple[Any, Any, str]:
    """(config, system, name): the explicit lumped model, or the variant of the options."""
    if cfg.lumped is not None:
        for opt, v in (("--model", model), ("--ring", ring), ("--carrier", carrier)):
            if v is not None:
                raise InputError(opt, v, "the input is an explicit lumped model "
                                 f"([lumped]); it has no tooth geometry: omit {opt}")
        from planetflex.system.lumped import lumped_system
        return cfg, lumped_system(cfg), "lumped"
    cfg = get_config(config, variant_overrides(model, ring, carrier) or None)
    from planetflex.runs.driver import build_model
    return cfg, build_model(cfg, cfg.solver.model, ring, carrier), cfg.solver.model


def _damping(cfg: Any, system: Any, angle: float, count: int) -> list[Any]:
    """Damping from the complex eigenvalues at ``angle`` and two more angles a third of a
    mesh cycle apart (issue 10)."""
    from planetflex.solve.damping import modal_damping

    if system.mesh is None or cfg.lumped is not None:
        return [modal_damping(system, angle, count)]
    step = 2.0 * math.pi / cfg.gears.ring.teeth / 3.0
    return [modal_damping(system, angle + k * step, count) for k in range(3)]


def _damping_json(table: list[Any]) -> list[dict[str, Any]]:
    return [{"theta_c": d.theta_c, "frequencies_hz": d.frequencies_hz,
             "damping_ratios": d.damping_ratios,
             "strain_energy_ratios": d.strain_energy_ratios} for d in table]


def _parse_range(text: str, rated: float) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise InputError("--speed-range", text, "must be LO:HI carrier speeds [rad/s]") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise InputError("--speed-range", text, "needs finite 0 <= LO < HI [rad/s]")
    return lo, hi


def _campbell(cfg: Any, model: str | None, ring: str | None, carrier: str | None,
              config: Path | None, speed_range: str | None, cases: str | None,
              json_out: bool, plot: Path | None, harmonics: int = 4) -> None:
    """``modes --campbell``: the resonance map of each case (issue 10), with the mesh
    harmonics k f_m for k = 1..``harmonics``."""
    from planetflex.runs.driver import build_model
    from planetflex.solve.campbell import excitations, resonance_map
    from planetflex.studies.cases import select_cases

    if cfg.lumped is not None:
        raise InputError("--campbell", "lumped", "needs the stage geometry (not [lumped])")
    base = get_config(config, variant_overrides(model, ring, carrier) or None)
    rated = base.loads.rated_carrier_speed
    rng = _parse_range(speed_range, rated) if speed_range else (0.25 * rated, 1.5 * rated)
    chosen = select_cases(cases) if cases else []
    runs = [(c.name, c.apply(base)) for c in chosen] or [("input", base)]
    maps = {}
    for name, c in runs:
        system = build_model(c, c.solver.model, ring, carrier)
        zr, npl, holes = c.gears.ring.teeth, c.gears.planets, c.bearings.ring_holes
        maps[name] = resonance_map(system, zr, npl, holes, rng, rated,
                                   lines=excitations(zr, npl, holes, harmonics))
    written: list[str] = []
    if plot is not None:
        from planetflex.plots.modes_plots import write_campbell
        written = [str(write_campbell(maps, Path(plot) / "campbell.png"))]
    if json_out:
        print_json({"model": base.solver.model, "speed_range": list(rng),
                    "operating_speed": rated, "plots": written,
                    "cases": [{"case": n, "modes_low_hz": m.low, "modes_high_hz": m.high,
                               "crossings": m.crossings(), "nearest": m.nearest()}
                              for n, m in maps.items()]})
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"resonance map at the operating speed {rated:g} rad/s "
                    f"(speed range {rng[0]:g}-{rng[1]:g} rad/s)")
    for col in ("case", "excitation", "excites", "line [Hz]", "nearest mode [Hz]", "margin",
                "crossings in range"):
        t.add_column(col, justify="left" if col in ("case", "excitation", "excites")
                     else "right")
    for n, m in maps.items():
        cross = m.crossings()
        for row in m.nearest():
            lo, hi = row["mode_hz"]
            k = sum(1 for c in cross if c["excitation"] == row["excitation"])
            t.add_row(n, row["excitation"], row["excites"], f"{row['frequency_hz']:.3f}",
                      f"{lo:.2f}" if abs(hi - lo) < 5e-3 else f"{lo:.2f}-{hi:.2f}",
                      f"{row['margin']:.1%}", str(k))
    con = Console()
    con.print(t)
    for p in written:
        con.print(f"wrote {p}")


def register(app: typer.Typer) -> None:
    """Add ``modes`` to the app."""

    @app.command("modes")
    def modes(
        config: Path | None = ConfigArg,
        model: str | None = typer.Option(
            None, "--model", help="lpm, rm or rfcdm (default: solver.model); not for an explicit "
                                  "[lumped] input, which is its own model"),
        ring: str | None = RingOpt,
        carrier: str | None = CarrierOpt,
        angle: float = typer.Option(0.0, "--angle", help="carrier angle theta_c [rad]"),
        count: int = typer.Option(20, "--count", help="number of modes to report (>= 1)"),
        json_out: bool = typer.Option(False, "--json", help="one JSON object on stdout"),
        plot: Path | None = typer.Option(None, "--plot",
                                         help="write mode-shape PNGs into this directory"),
        component: str | None = typer.Option(
            None, "--component", help="ring or carrier: condensed vs full FE frequencies"),
        campbell: bool = typer.Option(False, "--campbell", help=(
            "resonance map: the modes against k f_m (k = 1..4, --harmonics), hole and planet "
            "passing over "
            "a carrier-speed range, per case")),
        speed_range: str | None = typer.Option(None, "--speed-range", help=(
            "with --campbell: LO:HI carrier speeds [rad/s] (default 0.25-1.5 x rated)")),
        cases: str | None = typer.Option(None, "--cases", help=(
            "with --campbell: study cases to map beside the base input (table6, A, A0,A4, "
            "...)")),
        harmonics: int | None = typer.Option(None, "--harmonics", help=(
            "with --campbell: the mesh harmonics k f_m drawn, k = 1..N (default 4)")),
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
        extra = {"--speed-range": speed_range, "--cases": cases, "--harmonics": harmonics}
        for flag, value in extra.items():
            if not campbell and value is not None:
                raise InputError(flag, value, "goes with --campbell")
        if harmonics is not None and not 1 <= harmonics <= 50:
            raise InputError("--harmonics", harmonics, "must be an integer from 1 to 50")
        with output_folder(plot):
            if campbell:
                _campbell(cfg, model, ring, carrier, config, speed_range, cases, json_out,
                          plot, harmonics or 4)
            else:
                _modes(cfg, model, ring, carrier, config, angle, count, json_out, plot)



def _modes(cfg: Any, model: str | None, ring: str | None, carrier: str | None,
           config: Path | None, angle: float, count: int, json_out: bool,
           plot: Path | None) -> None:
    """``modes`` of the assembled system once the input and output folder are checked."""
    from planetflex.solve.classify import classify
    from planetflex.solve.modal import modal_analysis

    cfg, system, name = _system(cfg, model, ring, carrier, config)
    res = modal_analysis(system, angle)
    classes = classify(system, res)
    m = min(count, res.count)
    freqs = [float(f) for f in res.frequencies_hz[:m]]
    kinds = [c.kind for c in classes[:m]]
    mult = [c.multiplicity for c in classes[:m]]
    damp = _damping(cfg, system, angle, m)
    zeta = [float(z) for z in damp[0].damping_ratios]
    written: list[Path] = []
    if plot is not None:
        from planetflex.plots.modes_plots import write_mode_pictures
        written = write_mode_pictures(system, res, plot, m, classes)
    if json_out:
        print_json({"model": name, "theta_c": angle, "dofs": system.n,
                    "active_slices": res.active_slices, "rigid_modes": res.rigid_modes,
                    "frequencies_hz": freqs, "mode_types": kinds, "multiplicities": mult,
                    "damping_ratios": zeta, "damping_by_angle": _damping_json(damp),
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
    t.add_column("zeta [%]", justify="right")
    t.caption = ("zeta: damping ratio from the complex eigenvalues of (M, C, K) at this "
                 "angle (-: the free rotation, overdamped modes)")
    for i in range(m):
        z = zeta[i]
        t.add_row(str(i + 1), f"{freqs[i]:.3f}", kinds[i], str(mult[i]),
                  "-" if z != z else f"{100 * z:.3g}")
    con = Console()
    con.print(t)
    if written:
        con.print(f"wrote {len(written)} mode pictures to {plot}")
