"""`planetflex rate` end to end: the JSON layout, rating.md, simulated factors, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cli_inprocess import cli as _cli


def test_book_rating_json_layout(tmp_path: Path) -> None:
    res = _cli("rate", "--json", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["basis"] == "book" and d["editions"]["ISO 6336-2"] == "ISO 6336-2:2019"
    for mesh, other in (("sun_planet", "sun"), ("ring_planet", "ring")):
        m = d["meshes"][mesh]
        assert m["sigma_H0"] > 100                                  # MPa
        assert set(m["sigma_H"]) == {"planet", other}
        assert m["worst_planet"] is None
        for k in ("K_V", "K_Hbeta", "K_Halpha", "K_gamma"):
            assert m["factors"][k]["simulated"] is None and m["factors"][k]["iso"] >= 1.0
            assert m["factors"][k]["clause_iso"]
        assert m["factors"]["K_gamma"]["iso"] == 1.35               # IEC 61400-4, 5 planets
    g = d["gears"]
    assert set(g["sun"]["S_H"]) == {"sun_planet"} and set(g["ring"]["S_H"]) == {"ring_planet"}
    assert set(g["planet"]["S_H"]) == {"sun_planet", "ring_planet"}
    for gear in ("sun", "planet", "ring"):
        assert g[gear]["sigma_F"] > 0 and g[gear]["S_F"] > 1
    assert d["minimum"] == {"S_H": 1.25, "S_F": 1.56, "source": d["minimum"]["source"]}
    text = (tmp_path / "rating.md").read_text()
    assert "ISO 6336-1:2019 6.5" in text and "Out of scope" in text


@pytest.mark.parametrize("toml, key, rule", [
    ('[rating.ring]\ngrade = "XX-ZZ"\n', "rating.ring.grade", "must be one of"),
    ("[rating]\noperating_hours = -5.0\n", "rating.operating_hours", "must be > 0"),
    ("[rating]\nmin_safety_pitting = 0.9\n", "rating.min_safety_pitting", "must be >= 1"),
    ("[rating]\nmin_safety_bending = 0.5\n", "rating.min_safety_bending", "must be >= 1"),
])
def test_bad_rating_input_is_one_line_exit_2(tmp_path: Path, toml: str, key: str,
                                             rule: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(toml)
    res = _cli("rate", str(f))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and rule in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_simulated_rating_from_a_short_rm_run(tmp_path: Path) -> None:
    """A quasi-static mesh-cycle sweep and a short dynamic run of the RM from the quasi-static
    start: every simulated factor present, rating.md in the run. 10 ms are a fifth of a mesh
    cycle, so neither the planets' sequential mesh phasing (K_gamma 1.0037 here, 1.00000 over
    the revolution of docs/rating.md) nor the moving helical contact pattern (K_Hbeta 1.67
    here, 1.15 there) averages out; the notes say so."""
    cfg = tmp_path / "qs.toml"
    cfg.write_text('[solver]\nstart = "quasistatic"\n')
    qs, run = tmp_path / "qs", tmp_path / "run"
    r1 = _cli("quasistatic", str(cfg), "--model", "rm", "--span", "mesh", "--angles", "20",
              "--out", str(qs), "--json")
    assert r1.returncode == 0, r1.stderr
    r2 = _cli("run", str(cfg), "--model", "rm", "--duration", "0.01", "--out", str(run),
              "--no-plots", "--json")
    assert r2.returncode == 0, r2.stderr
    res = _cli("rate", str(run), "--quasistatic", str(qs), "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["basis"] == "simulated" and "book" in d
    for mesh in ("sun_planet", "ring_planet"):
        f = d["meshes"][mesh]["factors"]
        assert 0.98 < f["K_gamma"]["simulated"] < 1.02     # of the worst planet (product)
        assert 1.0 <= f["K_V"]["simulated"] < 1.1
        assert 1.0 <= f["K_Hbeta"]["simulated"] < 2.0
        assert f["K_Halpha"]["simulated"] >= 1.0
        assert d["meshes"][mesh]["worst_planet"] in range(1, 6)
        assert d["meshes"][mesh]["sigma_H_direct"]["planet"] > 0
    assert (run / "rating.md").is_file()
    assert any("revolutions" in n for n in d["notes"])          # < 1 revolution: said so
    assert any("mesh cycles" in n for n in d["notes"])
    # the K_V reference must be a quasi-static record of the same stage: one line, exit 2
    bad = _cli("rate", str(run), "--quasistatic", str(run))
    assert bad.returncode == 2 and "not a quasi-static record" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
