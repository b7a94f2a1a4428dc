"""The comparison families and the run of ``planetflex validate`` (docs/validation.md).

``--quick`` runs the static rows (Table 2, Figs. 13/14, Tables 4/5, Fig. 18) on the coarse CI
meshes; the full run adds, on the default meshes, Figs. 17 and 24 (the ring's shape and a ring
tooth's response by order), Figs. 19/27 (tooth loads against the stiffness decomposition),
Fig. 28 (four variants), Figs. 29-35 (the torque dip and drop, RFCDM against RM) and the
Table 6 trends. The quasi-static rows use a revolution of :data:`QS_ANGLES` angles; the
dynamic ones start from the quasi-static equilibrium at rated speed (:data:`DYNAMIC_RUNS`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import xarray as xr

from planetflex.config import Config
from planetflex.config.base import validate
from planetflex.config.io import config_to_dict
from planetflex.validation import (
    fe,
    geometry,
    ringshape,
    stiffness,
    table6,
    toothloads,
    torque,
    variants,
)
from planetflex.validation.rows import Row

#: the CI meshes (tests/test_fe_craig_bampton.py, tests/test_fe_carrier.py)
COARSE = {"fe.ring.mesh.size": 0.25, "fe.ring.mesh.seat_size": 0.06,
          "fe.carrier.mesh.size": 0.16, "fe.carrier.mesh.seat_size": 0.08}
#: quasi-static angles over a carrier revolution of the full run (Fig. 28, Table 6)
QS_ANGLES = 20
#: Table 6 cases of the full run (A0 is the RFCDM of Fig. 28)
TABLE6_CASES = ("A0", "A2", "A4", "B4", "B5", "C1")
#: the dynamic runs (name: input torque profile, simulated time [s] or None for one carrier
#: revolution, output.every): the paper's named dip and drop (system/loads.py) and one
#: revolution at rated torque; every run starts from the quasi-static equilibrium
DYNAMIC_RUNS: dict[str, tuple[str, float | None, int]] = {
    "dip": ("dip", 0.9, 10), "drop": ("drop", 0.8, 10), "rated": ("constant", None, 30)}


@dataclass
class Context:
    """What the families share: the base input (the meshes of the run), the Table 6 case
    inputs by name (built by the caller from ``planetflex.studies.cases``), the hole factors of
    every Table 6 case, and a memo of quasi-static runs."""

    cfg: Config
    quick: bool
    cases: Mapping[str, Config] = field(default_factory=dict)
    scales: Mapping[str, Sequence[float]] = field(default_factory=dict)
    memo: dict[str, xr.Dataset] = field(default_factory=dict)

    @property
    def mesh_label(self) -> str:
        return "coarse CI" if self.quick else "default"

    def quasistatic(self, cfg: Config, ring: str, carrier: str) -> xr.Dataset:
        """Quasi-static sweep of ``cfg`` (memoised on the input and the variant)."""
        from planetflex.runs.driver import run_quasistatic

        data = config_to_dict(cfg)
        data.pop("title", None)
        key = json.dumps([data, ring, carrier], sort_keys=True, default=str)
        if key not in self.memo:
            model = "rm" if (ring, carrier) == ("rigid", "rigid") else "rfcdm"
            self.memo[key] = run_quasistatic(cfg, model, ring=ring, carrier=carrier)
        return self.memo[key]

    def dynamic(self, run: str, model: str) -> xr.Dataset:
        """Dynamics of :data:`DYNAMIC_RUNS` ``run`` for ``model`` (rfcdm / rm), memoised."""
        from planetflex.runs.driver import run_dynamics

        profile, duration, every = DYNAMIC_RUNS[run]
        key = f"dynamic:{run}:{model}"
        if key not in self.memo:
            data = config_to_dict(self.cfg)
            data.setdefault("loads", {})["profile"] = profile
            data.setdefault("solver", {})["step"] = "compiled"
            data["solver"].pop("revolutions", None)
            data.setdefault("output", {})["every"] = every
            cfg: Config = validate(Config, data)
            self.memo[key] = run_dynamics(cfg, model, duration=duration,
                                          revolutions=1.0 if duration is None else None)
        return self.memo[key]


def _variants(ctx: Context) -> list[Row]:
    return variants.variant_rows(ctx.cfg, ctx.quasistatic)


def _rfcdm_qs(ctx: Context) -> xr.Dataset:
    return ctx.quasistatic(ctx.cfg, "flexible", "flexible")


def _fig24(ctx: Context) -> list[Row]:
    n = ctx.cfg.gears.planets
    return [ringshape.tooth_order_row(_rfcdm_qs(ctx), n),
            ringshape.tooth_spectrum_row(ctx.dynamic("rated", "rfcdm"), n)]


def _fig19_27(ctx: Context) -> list[Row]:
    from planetflex.gears.geometry import stage_geometry
    from planetflex.results.metrics import select_window
    from planetflex.system.loads import NAMED_PROFILES

    geo = stage_geometry(ctx.cfg.gears)
    eps = {m: geo.mesh(m).contact_ratio_total for m in ("sun_planet", "ring_planet")}
    rated = (0.0, NAMED_PROFILES["dip"][0][1])
    rf, rm = (select_window(ctx.dynamic("dip", m), rated) for m in ("rfcdm", "rm"))
    how = (f"dynamics from the quasi-static start, rated torque {rated[0]:g}-{rated[1]:g} s "
           "(before the dip)")
    return [toothloads.shape_row(rm, eps, "quasistatic", "RM, " + how),
            *toothloads.sd_rows(rf, rm, "quasistatic", how)]


def _fig29_35(ctx: Context) -> list[Row]:
    from planetflex.system.loads import NAMED_PROFILES

    dip, drop = NAMED_PROFILES["dip"], NAMED_PROFILES["drop"]
    rf, rm = ctx.dynamic("dip", "rfcdm"), ctx.dynamic("dip", "rm")
    rows = torque.displacement_rows(rf, rm, dip[0], "quasistatic")
    rows.append(torque.mesh_load_row(rf, rm, dip[0], dip[1], "quasistatic"))
    rows += torque.kgamma_rows(rf, rm, dip[0], "quasistatic")
    rows += torque.drop_rows(ctx.dynamic("drop", "rfcdm"), ctx.dynamic("drop", "rm"),
                             drop[0], "quasistatic")
    return rows


def _table6(ctx: Context) -> list[Row]:
    figs = {name: table6.case_figures(ctx.quasistatic(c, "flexible", "flexible"))
            for name, c in ctx.cases.items()}
    return table6.table6_rows(figs, ctx.scales, "quasistatic")


@dataclass(frozen=True)
class Family:
    """A comparison family: name (``--only``), what it compares, whether --quick runs it."""

    name: str
    title: str
    run: Callable[[Context], list[Row]]
    quick: bool


FAMILIES: tuple[Family, ...] = (
    Family("table2", "Table 2 contact ratios", lambda c: geometry.table2_rows(c.cfg), True),
    Family("stiffness", "Figs. 13/14 mesh stiffness vs ISO 6336-1",
           lambda c: stiffness.stiffness_rows(c.cfg), True),
    Family("table5", "Table 5 ring frequencies", lambda c: fe.ring_rows(c.cfg, c.mesh_label),
           True),
    Family("table4", "Table 4 carrier frequencies",
           lambda c: fe.carrier_rows(c.cfg, c.mesh_label, c.quick), True),
    Family("fig18", "Fig. 18 pin deflection", lambda c: fe.pin_rows(c.cfg, c.mesh_label), True),
    Family("fig17", "Fig. 17 ring shape order",
           lambda c: ringshape.shape_rows(_rfcdm_qs(c), c.cfg.gears.planets), False),
    Family("fig24", "Fig. 24 ring-tooth response order", _fig24, False),
    Family("fig19_27", "Figs. 19/27 tooth loads and the stiffness decomposition (Eq. 35)",
           _fig19_27, False),
    Family("fig28", "Fig. 28 like-for-like variants", _variants, False),
    Family("fig29_35", "Figs. 29-35 torque dip and drop, RFCDM against RM", _fig29_35, False),
    Family("table6", "Table 6 trends and contradictions", _table6, False),
)


def base_config(cfg: Config, quick: bool) -> Config:
    """``cfg`` with the run's meshes (coarse for --quick) and the full run's sweep."""
    data = config_to_dict(cfg)
    if quick:
        for key, value in COARSE.items():
            node = data
            *path, last = key.split(".")
            for p in path:
                node = node.setdefault(p, {})
            node[last] = value
    data.setdefault("solver", {})["quasistatic_angles"] = QS_ANGLES
    data["solver"]["quasistatic_span"] = "revolution"
    out: Config = validate(Config, data)
    return out


def select(only: Sequence[str] | None, quick: bool) -> list[Family]:
    """The families to run: ``only`` by name, else all (the quick ones with ``quick``)."""
    if only:
        names = {f.name for f in FAMILIES}
        bad = [n for n in only if n not in names]
        if bad:
            from planetflex.errors import InputError

            raise InputError("--only", ",".join(only),
                             f"unknown family {bad[0]!r}: use {', '.join(sorted(names))}")
        return [f for f in FAMILIES if f.name in only]
    return [f for f in FAMILIES if f.quick or not quick]


def run(ctx: Context, families: Sequence[Family],
        progress: Callable[[str], None] | None = None) -> tuple[list[Row], dict[str, float]]:
    """Rows of every family, and each family's wall time [s]."""
    rows: list[Row] = []
    seconds: dict[str, float] = {}
    for f in families:
        if progress is not None:
            progress(f.title)
        t0 = time.perf_counter()
        rows.extend(replace(r, family=f.name) for r in f.run(ctx))
        seconds[f.name] = time.perf_counter() - t0
    return rows, seconds


def as_json(rows: Sequence[Row], seconds: Mapping[str, float], quick: bool) -> dict[str, Any]:
    """The ``--json`` object: ``rows`` (list of row dicts), ``seconds``, ``quick``."""
    return {"quick": quick, "rows": [r.as_dict() for r in rows], "seconds": dict(seconds),
            "unexplained": sum(r.verdict == "differs: unexplained" for r in rows)}
