"""``planetflex validate`` and the Table 6 report (issue 14).

References the code does not produce: Tan et al. 2023 Table 2 (contact ratios), Table 5
(free ring frequencies), the paper's stated Table 6 trends (section 4.4: K_gamma falls as the
ring-hole stiffness Kr falls, A0 > A2 > A4; a failed hole raises it, C1 > C0) and the
structure of its Table 6 (B5 is B4 rotated by 10 holes, B6 is A4), checked on the case
definitions of planetflex.studies.cases.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from planetflex.cli import main
from planetflex.studies.cases import TABLE6
from planetflex.validation import table6
from planetflex.validation.rows import relative_row

#: the coarse CI carrier of tests/test_rfcdm.py with the default ring mesh. The coarse CI
#: ring (0.25 / 0.06 m) is not fit for this trend: with it, A2 gives max K_gamma 1.0086
#: against A0's 1.0024 (5 angles; default ring 1.0026 vs 1.0032), the order reversed, while
#: its free frequencies match the default ring's to 0.2 %. Both parts statically condensed
#: (fe.modes = 0, no residual vectors): a quasi-static solve loads the parts at their
#: masters only, where static condensation is exact, so K_gamma is the Craig-Bampton
#: parts' (measured equal to 4e-13) for less of a cold build (the default ring has no
#: interior mode below the cut-off, so only its 48 residual vectors go: 320 s against 428 s
#: of condensation in the two full runs at load 4-6; the carrier 9 s against 56-74 s)
COARSE_TOML = """
[gears.stiffness]
slices = 10
[fe]
modes = 0
residual_vectors = 0
[fe.carrier.mesh]
size = 0.2
seat_size = 0.1
[solver]
quasistatic_angles = 5
"""


def test_relative_row_verdicts() -> None:
    ok = relative_row("f", "x", "Table 5", 100.0, 100.3, "fe", tol=0.005)
    assert ok.verdict == "agrees" and ok.difference == "+0.300 %"
    known = relative_row("f", "x", "Table 4", 100.0, 105.0, "fe", tol=0.03,
                         expected=(0.0, 0.06), reason_explained="fit")
    assert known.verdict == "differs: explained" and known.reason == "fit"
    bad = relative_row("f", "x", "Table 4", 100.0, 110.0, "fe", tol=0.03, expected=(0.0, 0.06))
    assert bad.verdict == "differs: unexplained"


def test_order_resolution() -> None:
    # K_gamma compares the excess over 1: 1.0030 vs 1.0029 differ by 3.3 % of the excess
    assert table6.order_holds("kgamma_ring_max", 1.0030, 1.0029) is True
    assert table6.order_holds("kgamma_ring_max", 1.0029, 1.0030) is False
    assert table6.order_holds("kgamma_ring_max", 1.00300, 1.00299) is None
    assert table6.order_holds("rms_ring_hole", 1.0e-4, 0.99e-4) is None


def test_table6_contradictions_on_the_case_definitions() -> None:
    """Paper Table 6 as tabulated: B5 (holes 1-5, 11-20) is B4 (1-15) rotated by 10 holes;
    B6 (all holes 0.01 Kr) is A4. Both rows are 'paper inconsistent' with that evidence."""
    scales = {k: c.ring_holes.scales(20) for k, c in TABLE6.items() if c.ring_holes}
    assert np.array_equal(np.roll(scales["B4"], 10), scales["B5"])
    rows = table6.contradiction_rows({}, scales, "quasistatic")
    assert [r.verdict for r in rows] == ["paper inconsistent"] * 2
    assert "rotated by 10 holes (180 deg)" in rows[0].planetflex
    assert "identical hole factors" in rows[1].planetflex
    broken = dict(scales, B6=[0.01] * 19 + [1.0])
    assert table6.contradiction_rows({}, broken, "quasistatic")[1].verdict != \
        "paper inconsistent"


def test_validate_smoke_table2_and_table5(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    """A <= 60 s subset of validate (warm cache): Table 2 and Table 5 rows agree.
    Measured: contact ratios +1.1e-5 / -2.5e-5; ring pairs 1/2 .. 5/6 on the CI mesh -0.04,
    -0.004, +0.27 % (tolerance 0.5 %), 7/8 .. 11/12 +0.63, +1.06, +1.04 % (1.5 %)."""
    out = tmp_path / "v"
    rc = main(["validate", "--quick", "--only", "table2,table5", "--json", "--out", str(out)])
    obj = json.loads(capsys.readouterr().out)
    assert rc == 0
    rows = obj["rows"]
    assert {r["family"] for r in rows} == {"table2", "table5"} and len(rows) == 2 + 12
    for r in rows:
        assert r["verdict"] == "agrees", r
        assert set(r) >= {"item", "paper", "planetflex", "difference", "verdict", "reason",
                          "start", "tolerance"}
    assert (out / "report.md").is_file() and (out / "validate.json").is_file()
    assert "Table 5" in (out / "report.md").read_text()


def test_validate_bad_family_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "--only", "table9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--only" in err[0]


# in make test (issue 14 asks one real-model Table 6 trend in CI): with a cold FE cache most
# of it is the default ring's static condensation (the coarse CI ring reverses the A trend)
def test_table6_trend_real_model_quasistatic(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Real RFCDM (default ring mesh, coarse CI carrier, both statically condensed), 5
    quasi-static angles over a revolution, through ``planetflex study``: the paper's trends
    A0 > A2 > A4 and C1 > C0 (= A0) of max K_gamma hold beyond the resolution (2 % of
    K_gamma - 1), and report.md states them. Measured: A0 1.00319, A2 1.00260, A4 1.00173,
    C1 1.00682 (steps of 19 %, 33 % and 53 % of the excess; the same with Craig-Bampton
    parts to 4e-13; default meshes, 25 angles: 1.00279, 1.00236, 1.00162, C1 1.01078)."""
    cfg = tmp_path / "coarse.toml"
    cfg.write_text(COARSE_TOML)
    out = tmp_path / "s"
    rc = main(["study", str(cfg), "--cases", "A0,A2,A4,C1", "--analysis", "quasistatic",
               "--workers", "1", "--no-plots", "--json", "--out", str(out)])
    obj = json.loads(capsys.readouterr().out)
    assert rc == 0
    kg = {r["case"]: r["kgamma_ring_max"] for r in obj["cases"]}
    for a, b in (("A0", "A2"), ("A2", "A4"), ("C1", "A0")):
        assert table6.order_holds("kgamma_ring_max", kg[a], kg[b]) is True, (a, b, kg)
    assert math.isfinite(kg["A4"])
    text = (out / "report.md").read_text()
    assert "| Table 6 A: max K_gamma falls with Kr |" in text
    assert "paper inconsistent" in text and obj["report"] == str(out / "report.md")


def test_case_apply_keeps_revolutions() -> None:
    """A base input with solver.revolutions (``study --revolutions 1``) stays valid for
    every case (the dump of the base input also holds the default duration)."""
    from planetflex.config import load_config

    base = load_config(None, {"solver.revolutions": 1.0})
    cfg = TABLE6["B5"].apply(base)
    assert cfg.solver.revolutions == 1.0
    assert tuple(cfg.bearings.ring_hole_scale) == TABLE6["B5"].ring_holes.scales(20)  # type: ignore[union-attr]


def test_reasons_are_given_only_where_they_were_shown() -> None:
    """A reversed order is 'differs: explained' only for the analysis whose reason is shown in
    the docs: the dynamic case-A K_gamma trend (the resonance of docs/validation.md) and the
    quasi-static C1 > C0 sun RMS (angle sampling); the same reversal elsewhere stays
    'differs: unexplained'."""
    nan = float("nan")
    base = dict.fromkeys(table6.FIGURES, nan)
    a = {c: dict(base, kgamma_ring_max=1.0 + 0.001 * (k + 1), rms_sun_vib=3e-6)
         for k, c in enumerate(("A0", "A1", "A2", "A3", "A4"))}      # rises: reversed
    a["C1"] = dict(base, kgamma_ring_max=1.02, rms_sun_vib=2.8e-6)    # C1 < A0 in sun RMS
    trend = {t.name: t for t in table6.TRENDS}
    ka = trend["A: max K_gamma falls with Kr"]
    dyn = table6.trend_row(ka, a, "quasistatic", "dynamics")
    qs = table6.trend_row(ka, a, "quasistatic", "quasistatic")
    assert dyn is not None and qs is not None
    assert dyn.verdict == "differs: explained" and "resonance" in dyn.reason
    assert qs.verdict == "differs: unexplained"
    sun = trend["C1 > C0: RMS u_eq sun (about the mean)"]
    qs = table6.trend_row(sun, a, "quasistatic", "quasistatic")
    dyn = table6.trend_row(sun, a, "quasistatic", "dynamics")
    assert qs is not None and dyn is not None
    assert qs.verdict == "differs: explained" and "20 and 25 angles" in qs.reason
    assert dyn.verdict == "differs: unexplained"
    # the order that holds is 'agrees' whatever the analysis
    kc = trend["C1 > C0: max K_gamma"]
    assert table6.trend_row(kc, a, "quasistatic", "dynamics").verdict == "agrees"  # type: ignore[union-attr]
