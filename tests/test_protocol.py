"""The dynamic protocol (issue 10): start in equilibrium, torque ramp, whole revolutions,
spectral lines, resonance map.

References: closed forms (the ramped profile and its slope, the balancing speed of the
quadratic law, a tabulated law inverted by hand, the crossing speed of a line with a mode),
a synthetic record with a known spectrum, and the physics of a start in equilibrium (an RM
started at the quasi-static state under constant torque stays there: no start-up wave).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planetflex.config import load_config
from planetflex.errors import InputError
from planetflex.results import metrics
from planetflex.solve.campbell import Excitation, ResonanceMap, excitations
from planetflex.system.loads import balancing_carrier_speed, load_law, torque_profile
from synthetic_results import make_dataset


def test_ramp_multiplies_the_profile_and_its_slope() -> None:
    cfg = load_config(overrides={"loads.ramp_time": 0.2, "loads.profile": "custom",
                                 "loads.profile_time": [0.0, 1.0],
                                 "loads.profile_torque": [1.0, 0.5]})
    p = torque_profile(cfg.loads)
    t0 = 4e6
    for t in (0.0, 0.05, 0.1999, 0.3, 2.0):
        base = t0 * (1.0 - 0.5 * min(t, 1.0))
        want = base * min(t / 0.2, 1.0)
        assert p(t) == pytest.approx(want, rel=1e-12)
    # d/dt [t/T (a + b t)] = (a + 2 b t)/T inside the ramp; the profile's slope after it
    a, b = t0, -0.5 * t0
    assert p.slope(0.1) == pytest.approx((a + 2 * b * 0.1) / 0.2, rel=1e-12)
    assert p.slope(0.5) == pytest.approx(b, rel=1e-12)


def test_balancing_speed_quadratic_and_table() -> None:
    cfg = load_config()
    law = load_law(cfg.loads, 32, 93)
    # T_L = T0 zs/(zs+zr) (w/w_r)^2 = Tin zs/(zs+zr)  ->  w_c = 1.3 sqrt(Tin / T0)
    assert balancing_carrier_speed(law, 4e6, 32, 93) == pytest.approx(1.3, rel=1e-12)
    assert balancing_carrier_speed(law, 1e6, 32, 93) == pytest.approx(0.65, rel=1e-12)
    tab = load_config(overrides={"loads.load_law": "table", "loads.load_speed": [0.0, 5.0],
                                 "loads.load_torque": [0.0, 2.048e6]})
    law_t = load_law(tab.loads, 32, 93)
    # sun torque 4e6 * 32/125 = 1.024e6 N m: half the table, w_s = 2.5, w_c = 2.5 / (125/32)
    assert balancing_carrier_speed(law_t, 4e6, 32, 93) == pytest.approx(2.5 * 32 / 125)
    short = load_config(overrides={"loads.load_law": "table", "loads.load_speed": [0.0, 5.0],
                                   "loads.load_torque": [0.0, 1e5]})
    with pytest.raises(InputError, match="loads.load_torque"):
        balancing_carrier_speed(load_law(short.loads, 32, 93), 4e6, 32, 93)


def test_spectral_lines_of_a_known_record() -> None:
    ds = make_dataset(n=4096, dt=1e-3, ripple=0.1)             # mesh ripple at f_m
    fm = 93 * 1.3 / (2 * math.pi)
    # add a 4 Hz line (below the 10 Hz split) of half the ripple's amplitude
    t = ds.time.values
    ds["mesh_load"] = ds.mesh_load + 3e4 * np.sin(2 * math.pi * 4.0 * t)[:, None, None]
    fd, ad, fl, al = metrics.spectral_lines(ds)
    df = 1.0 / (t.size * 1e-3)
    assert abs(fd - fm) <= df                                 # within one bin
    assert ad == pytest.approx(6e4, rel=0.05)                 # 0.1 * 6e5 (Hann scalloping)
    assert abs(fl - 4.0) <= df and al == pytest.approx(3e4, rel=0.1)


def test_percentile_and_summary_keys() -> None:
    assert metrics.percentile([1, 2, 3, 4, 5], 95) == pytest.approx(4.8)
    ds = make_dataset(n=1024, dt=1e-3)
    s = metrics.summary(ds)
    for key in ("kgamma_ring_p95", "kgamma_mean_load_ring", "dominant_frequency_hz",
                "low_frequency_line_hz"):
        assert key in s
    assert s["kgamma_ring_max"] >= s["kgamma_ring_p95"] >= s["kgamma_ring_mean"]


def test_excitation_families_parker_lin() -> None:
    # zr = 93, Np = 5: l = 1 and 4 excite planet modes only, l = 2 and 3 translational
    # (l zr +- 1 divisible by 5), l = 5 rotational (Parker & Lin 2004)
    kinds = {e.name: e.kind for e in excitations(93, 5, 20, harmonics=5)}
    assert kinds == {"f_m": "planet", "2 f_m": "translational", "3 f_m": "translational",
                     "4 f_m": "planet", "5 f_m": "rotational", "hole passing": "support",
                     "planet passing": "ring"}


def test_resonance_map_crossing_speed() -> None:
    m = ResonanceMap(low=np.array([0.0, 38.0]), high=np.array([0.0, 39.0]),
                     lines=(Excitation("2 f_m", 186.0, "translational"),),
                     speed_range=(0.5, 2.0), operating_speed=1.4, angles=np.zeros(3))
    (c,) = m.crossings()
    assert c["mode"] == 2
    assert c["carrier_speed"] == pytest.approx([2 * math.pi * 38 / 186, 2 * math.pi * 39 / 186])
    (near,) = m.nearest()
    f = 186 * 1.4 / (2 * math.pi)                             # 41.4 Hz, above the band
    assert near["frequency_hz"] == pytest.approx(f)
    assert near["margin"] == pytest.approx((f - 39.0) / f)
    inside = ResonanceMap(m.low, m.high, m.lines, m.speed_range, 1.3, m.angles)
    assert inside.nearest()[0]["margin"] == 0.0               # 38.5 Hz inside [38, 39]


def test_rm_started_in_equilibrium_stays_there() -> None:
    # constant torque, quasi-static start at the balancing speed: no start-up transient, the
    # carrier speed stays at 1.3 rad/s and the planet-1 mesh load moves only with the mesh
    # (compare: from rest the load overshoots its mean by ~80 % in the first 0.05 s)
    from planetflex.runs.driver import run_dynamics

    cfg = load_config(overrides={"solver.duration": 0.05, "output.every": 5})
    ds = run_dynamics(cfg, "rm")
    assert ds.attrs["start"] == "quasistatic"
    w = ds.carrier_speed.values
    assert np.abs(w - 1.3).max() < 1e-3 * 1.3
    f = ds.mesh_load.sel(mesh="ring_planet", planet=1).values
    assert f.max() < 1.1 * f.mean()


def test_campbell_harmonics_option() -> None:
    """``modes --campbell --harmonics 6`` maps k f_m up to k = 6 (the case-A resonance of
    docs/validation.md sits at 6 f_m): the line at the rated speed is 6 zr Omega / 2 pi
    (closed form); an out-of-range count or the option without --campbell is one line."""
    import json
    import math

    from cli_inprocess import cli

    res = cli("modes", "--model", "rm", "--campbell", "--harmonics", "6", "--json")
    assert res.returncode == 0, res.stderr
    lines = {n["excitation"]: n for n in json.loads(res.stdout)["cases"][0]["nearest"]}
    assert set(lines) >= {"f_m", "6 f_m"} and "7 f_m" not in lines
    rated = load_config().loads.rated_carrier_speed
    assert lines["6 f_m"]["frequency_hz"] == pytest.approx(6 * 93 * rated / (2 * math.pi),
                                                           rel=1e-12)
    for args in (("--campbell", "--harmonics", "0"), ("--harmonics", "6")):
        bad = cli("modes", "--model", "rm", *args)
        assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
        assert "--harmonics" in bad.stderr
