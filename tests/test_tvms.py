"""Sliced helical TVMS (planetflex.gears.tvms) and the ``planetflex tvms`` command.

References the code does not produce: the spur single/double-contact fractions
(eps_alpha - 1), the continuous face-width integral K(u) = (1/tan b_b) int_{u-B tan b_b}^u k ds
of the tabulated curve (exact, here), the direct PEM at table midpoints, ISO 6336-1 (method B)
as the sanity band of DESIGN.md 3.5 for the paper's Fig. 13 pair (Tan et al. 2023, section 3.2:
20/20 teeth, mn 3 mm, beta 15 deg, b 30 mm) and both meshes of the reference stage (Table 2).
"""

from __future__ import annotations

import json
import math
import tracemalloc

import numpy as np
import pytest

from planetflex.cli import main
from planetflex.config.gears import Gears
from planetflex.gears.geometry import stage_geometry
from planetflex.gears.iso6336 import mesh_iso_stiffness
from planetflex.gears.tvms import (
    mean_mesh_stiffness,
    mesh_stiffness_curve,
    pair_on_path,
    single_pair_curve,
    slice_centres,
    slice_in_contact,
    slice_positions,
    sliced_stiffness,
    slot_count,
    slot_positions,
    tooth_engaged,
    tooth_models,
)

REF = Gears()
SPUR = Gears(helix_angle_deg=0.0, center_distance=0.767067)


def fig13_gears(**extra) -> Gears:
    """The paper's Fig. 13 external pair as the sun-planet mesh of a 20/20/60 stage."""
    data = dict(normal_module=0.003, helix_angle_deg=15.0, face_width=0.03, planets=4,
                sun=dict(teeth=20, profile_shift=0.0), planet=dict(teeth=20, profile_shift=0.0),
                ring=dict(teeth=60, profile_shift=0.0))
    data.update(extra)
    return Gears.model_validate(data)


@pytest.fixture(scope="module")
def stage():
    return stage_geometry(REF)


@pytest.fixture(scope="module")
def sp_curve(stage):
    return single_pair_curve(stage, "sun_planet", REF)


def test_slice_rule(stage):
    """DESIGN.md 3.4: leading face z = -h B/2 has s = u, trailing face s = u - B tan(b_b);
    the tooth window is (eps_alpha + eps_beta) p_bt with eps_beta = B sin(beta)/(pi mn)."""
    mesh = stage.sun_planet
    b = stage.face_width
    tb = math.tan(stage.planet.base_helix_angle)
    z = slice_centres(b, 4)
    np.testing.assert_allclose(z, [-3 * b / 8, -b / 8, b / 8, 3 * b / 8], rtol=1e-15)
    for h in (1, -1):
        assert slice_positions(0.3, -h * b / 2, h, b, tb) == pytest.approx(0.3, abs=1e-15)
        assert slice_positions(0.3, h * b / 2, h, b, tb) == pytest.approx(0.3 - b * tb, rel=1e-15)
    L = mesh.path_length
    assert list(slice_in_contact([-1e-15, 0.0, L, L * (1 + 1e-12)], L)) == [False, True, True,
                                                                             False]
    eps_beta = b * math.sin(math.radians(REF.helix_angle_deg)) / (math.pi * REF.normal_module)
    window = (mesh.contact_ratio_transverse + eps_beta) * mesh.base_pitch
    assert L + b * tb == pytest.approx(window, rel=1e-12)
    assert list(tooth_engaged([0.0, window * (1 - 1e-12), window * (1 + 1e-9)], L, b, tb)) == [
        True, True, False]
    assert slot_count(mesh) == 2 and slot_count(stage.ring_planet) == 2


def test_spur_limit_equals_spur_result_times_width():
    """beta = 0: every slice sees the same s, the sliced sum is exactly k(u) B for any Nk
    (the reference stage made spur at a = 0.767067 m, given: spur shifts give no common a)."""
    g = SPUR
    st = stage_geometry(g)
    for mesh_name in ("sun_planet", "ring_planet"):
        curve = single_pair_curve(st, mesh_name, g, ring_foundation="internal")
        mesh = st.mesh(mesh_name)
        ang = np.linspace(0.0, 2 * 2 * math.pi / st.planet.teeth, 997)
        phase = st.phase_sun[0] if not mesh.internal else st.phase_ring[0] + st.phase_sun_ring
        u = slot_positions(ang, phase, st.planet.teeth, slot_count(mesh), st.planet.base_radius)
        spur = np.sum(curve(u), axis=-1) * st.face_width
        for nk in (1, 7, 20):
            k = mesh_stiffness_curve(st, mesh_name, ang, g, slices=nk, curve=curve)
            np.testing.assert_allclose(k, spur, rtol=1e-13)


def test_spur_double_contact_fraction_is_eps_alpha_minus_one():
    """Spur mesh: two pairs share the load over a fraction eps_alpha - 1 of every mesh
    cycle (the classical single/double tooth contact zones)."""
    g = SPUR
    st = stage_geometry(g)
    for mesh in (st.sun_planet, st.ring_planet):
        n = 200_000
        ang = (np.arange(n) + 0.5) / n * 2 * math.pi / st.planet.teeth
        u = slot_positions(ang, 0.0, st.planet.teeth, slot_count(mesh), st.planet.base_radius)
        pairs = np.sum(slice_in_contact(u, mesh.path_length), axis=-1)
        assert set(np.unique(pairs)) == {1, 2}
        assert np.mean(pairs == 2) == pytest.approx(mesh.contact_ratio_transverse - 1, abs=2e-5)


def _cumulative(curve):
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (curve.stiffness[1:] + curve.stiffness[:-1])
                                           * np.diff(curve.s))])

    def F(s):
        s = np.clip(s, 0.0, curve.path_length)
        i = np.clip(np.floor(s / curve.spacing).astype(int), 0, curve.s.size - 2)
        f = s - curve.s[i]
        k0, k1 = curve.stiffness[i], curve.stiffness[i + 1]
        return cum[i] + k0 * f + 0.5 * (k1 - k0) / curve.spacing * f * f
    return F


def test_slices_converge_first_order_to_the_face_integral(sp_curve):
    """Sliced sum -> the continuous face-width integral of the same curve. Slices enter and
    leave contact with a jump, so the midpoint rule is first order: the fitted log-log slope
    of both the max and the RMS error over Nk = 5..160 is -1 +- 0.25 (measured: max error
    13 % at Nk = 5, 3.0 % at 20, 0.30 % at 160 of the mean)."""
    c = sp_curve
    F = _cumulative(c)
    w = c.face_width * c.tan_base_helix
    u = np.mod(np.linspace(0, 2 * c.base_pitch, 4001)[:, None] + np.arange(2) * c.base_pitch,
               2 * c.base_pitch)
    exact = np.sum(F(u) - F(u - w), axis=1) / c.tan_base_helix
    nks = np.array([5, 10, 20, 40, 80, 160])
    emax, erms = [], []
    for nk in nks:
        e = (sliced_stiffness(c, u, int(nk)) - exact) / exact.mean()
        emax.append(np.max(np.abs(e)))
        erms.append(np.sqrt(np.mean(e * e)))
    for err in (emax, erms):
        slope = np.polyfit(np.log(nks), np.log(err), 1)[0]
        assert -1.25 < slope < -0.75
    assert emax[2] < 0.05 and emax[-1] < 0.005


def test_mean_is_exact_for_any_slicing(stage, sp_curve):
    """mean_mesh_stiffness = (B/p_bt) int k ds (Gauss on the PEM) equals the sampled cycle
    mean of the sliced curve for any Nk, and the trapezoid integral of the table."""
    m = mean_mesh_stiffness(stage, "sun_planet", REF)
    trap = stage.face_width / sp_curve.base_pitch * float(
        np.sum(0.5 * (sp_curve.stiffness[1:] + sp_curve.stiffness[:-1]) * np.diff(sp_curve.s)))
    assert trap == pytest.approx(m, rel=1e-5)
    n = 6000
    ang = (np.arange(n) + 0.5) / n * 2 * (2 * math.pi / stage.planet.teeth)
    for nk in (3, 20):
        k = mesh_stiffness_curve(stage, "sun_planet", ang, REF, slices=nk, curve=sp_curve)
        assert float(np.mean(k)) == pytest.approx(m, rel=2e-4)
    # the curve repeats every mesh period 2 pi / zp
    k1 = mesh_stiffness_curve(stage, "ring_planet", ang[:500], REF)
    k2 = mesh_stiffness_curve(stage, "ring_planet", ang[:500] + 2 * math.pi / stage.planet.teeth,
                              REF)
    np.testing.assert_allclose(k1, k2, rtol=1e-9)


def test_table_interpolation_is_second_order(stage):
    """Linear table vs the direct PEM at cell midpoints: error ~ h^2 (slope 2 +- 0.15) on the
    sun-planet curve. (The reference ring mesh has a slope kink where its contacts below the
    planet's form circle are held at the form circle: there the table is first order.)"""
    mesh = stage.sun_planet
    ta, tb = tooth_models(stage, "sun_planet", REF)
    errs, hs = [], []
    for n in (26, 51, 101, 201):
        c = single_pair_curve(stage, "sun_planet", REF, table_points=n)
        mid = 0.5 * (c.s[1:] + c.s[:-1])
        direct = pair_on_path(mesh, ta, tb, mid).stiffness
        errs.append(np.max(np.abs(c(mid) / direct - 1)))
        hs.append(c.spacing)
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 1.85 < slope < 2.15
    assert errs[-1] < 1e-4


def test_evaluator_matches_interp_and_allocates_nothing(sp_curve):
    """evaluate(s, out): np.interp inside the path, 0 outside; no allocation per call."""
    n = 20_000
    rng = np.random.default_rng(1)
    s = rng.uniform(-0.2 * sp_curve.path_length, 1.2 * sp_curve.path_length, n)
    s[:3] = [0.0, sp_curve.path_length, 0.5 * sp_curve.spacing]
    out = np.empty(n)
    ev = sp_curve.evaluator(n)
    assert ev.evaluate(s, out) is out
    ref = np.interp(s, sp_curve.s, sp_curve.stiffness)
    ref[(s < 0) | (s > sp_curve.path_length)] = 0.0
    np.testing.assert_allclose(out, ref, rtol=1e-13, atol=0.0)
    ev.evaluate(s, out)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    for _ in range(50):
        ev.evaluate(s, out)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak - before < 4096           # one temporary of s would be 160 kB


#: ISO 6336-1 (method B): c' = c'th CM CR CB cos(beta) with CM = 0.8, the standard's
#: empirical reduction of the theoretical single stiffness to measured values (solid blanks)
ISO_CM = 0.8


def _band(stage, mesh_name, gears, ring_foundation):
    """(single-pair max / c' b, cycle mean / c_gamma_alpha b, cycle mean / single-pair max,
    ISO 6336-1 method B: c_gamma_alpha / c' = 0.75 eps_alpha + 0.25)."""
    iso = mesh_iso_stiffness(stage.mesh(mesh_name), gears.rack.dedendum_coefficient)
    curve = single_pair_curve(stage, mesh_name, gears, ring_foundation=ring_foundation)
    b = stage.face_width
    k_max = curve.maximum * b
    k_mean = mean_mesh_stiffness(stage, mesh_name, gears, ring_foundation=ring_foundation)
    iso_ratio = 0.75 * stage.mesh(mesh_name).contact_ratio_transverse + 0.25
    return (k_max / (iso.si(iso.c_single) * b), k_mean / (iso.si(iso.c_gamma_alpha) * b),
            k_mean / k_max, iso_ratio)


@pytest.mark.parametrize("case,mesh_name,foundation,tol_single", [
    ("fig13", "sun_planet", "none", 0.12),            # measured +4.8 %
    ("ref", "sun_planet", "none", 0.15),              # measured -5.8 %
    ("ref", "ring_planet", "internal", 0.23),         # measured -9.1 %
])
def test_iso6336_sanity_band(stage, case, mesh_name, foundation, tol_single):
    """DESIGN.md 3.5: single-pair max within 0.8-1.5 c' b and mean within 0.8-1.5 c_ga b
    (ISO 6336-1 method B). Then against ISO itself, not against this code's earlier output:
    (1) the PEM is a theoretical elastic model, so its single-pair maximum is compared with
    ISO's theoretical single stiffness c'th CR CB cos(beta) b = c' b / CM, to about 2.5 x
    the measured deviation (``tol_single``: ISO's q' is a fit, the PEM another model);
    (2) the cycle mean over the single-pair maximum of the sliced curve against ISO's
    c_gamma_alpha / c' = 0.75 eps_alpha + 0.25 (measured -2.6 %, -4.4 %, -3.3 %)."""
    g = fig13_gears() if case == "fig13" else REF
    st = stage_geometry(g) if case == "fig13" else stage
    single, mean, mean_over_max, iso_ratio = _band(st, mesh_name, g, foundation)
    assert 0.8 <= single <= 1.5 and 0.8 <= mean <= 1.5
    assert abs(single * ISO_CM - 1) <= tol_single, single * ISO_CM
    assert abs(mean_over_max / iso_ratio - 1) <= 0.1, mean_over_max / iso_ratio


def test_rfcdm_ring_variant_is_reported_stiffer(stage):
    """Without the internal foundation term (RFCDM: the FE rim adds it) the ring mesh is
    stiffer than the RM/LPM variant, and its single-pair curve keeps ISO 6336-1's
    c_gamma_alpha / c' = 0.75 eps_alpha + 0.25 as the cycle-mean / maximum ratio (measured
    -4.3 %; `internal` -3.3 %). Its single-pair maximum lies 31 % above ISO's theoretical
    c'th CR CB cos(beta) b, which holds a gear body: the rigid rim has no foundation
    compliance (the FE ring adds it back), while `internal` lies 9 % below."""
    s_none, m_none, r_none, iso_ratio = _band(stage, "ring_planet", REF, "none")
    s_int, m_int, _, _ = _band(stage, "ring_planet", REF, "internal")
    assert s_none > s_int and m_none > m_int
    assert abs(r_none / iso_ratio - 1) <= 0.1, r_none / iso_ratio   # measured -4.3 %
    assert s_none * ISO_CM > 1.0 > s_int * ISO_CM                    # measured 1.309 / 0.909


# ----------------------------------------------------------------------------- CLI

def _captured_figures(monkeypatch, module) -> list:
    """Figures passed to ``module.save_figure`` (still written), to check what they plot."""
    figs: list = []
    real = module.save_figure

    def keep(fig, path, dpi=None):
        figs.append(fig)
        return real(fig, path, dpi)

    monkeypatch.setattr(module, "save_figure", keep)
    return figs


def _png_pixels(path) -> tuple[int, int]:
    import matplotlib.image as mpimg

    return mpimg.imread(path).shape[:2]


def test_cli_json(capsys, tmp_path, monkeypatch):
    from planetflex.plots import tvms_plots

    figs = _captured_figures(monkeypatch, tvms_plots)
    png = tmp_path / "rp.png"
    code = main(["tvms", "--mesh", "ring-planet", "--ring-foundation", "internal", "--json",
                 "--plot", str(png)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("mean", "min", "max", "angle", "stiffness", "single_pair_max"):
        assert key in data
    k = np.array(data["stiffness"])
    ang = np.array(data["angle"])
    assert k.size == ang.size and ang[-1] - ang[0] >= 2 * data["mesh_period"] * (1 - 1e-12)
    assert data["min"] <= data["mean"] <= data["max"]
    assert data["min"] == pytest.approx(k.min()) and data["max"] == pytest.approx(k.max())
    st = stage_geometry(REF)
    assert data["mean"] == pytest.approx(
        mean_mesh_stiffness(st, "ring_planet", REF, ring_foundation="internal"), rel=1e-12)
    assert data["mean"] == pytest.approx(float(np.mean(k[:-1])), rel=2e-3)
    # the picture: the reported curve over planet rotation in GN/m, its mean line, 8 x 9 in
    # at 120 dpi
    assert len(figs) == 1 and _png_pixels(png) == (1080, 960)
    ax1 = figs[0].axes[0]
    curve, mean_line = ax1.lines[0], ax1.lines[1]
    np.testing.assert_allclose(curve.get_xdata(), np.degrees(ang), rtol=1e-12)
    np.testing.assert_allclose(curve.get_ydata(), k / 1e9, rtol=1e-12)
    assert mean_line.get_ydata()[0] == pytest.approx(data["mean"] / 1e9, rel=1e-12)


def test_cli_table_and_errors(capsys):
    assert main(["tvms", "--mesh", "sun-planet"]) == 0
    out = capsys.readouterr().out
    assert "sun_planet" in out and "ISO 6336-1" in out
    assert main(["tvms", "--mesh", "sun-ring"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "planetflex: error: --mesh = sun-ring: must be sun-planet or ring-planet"
    assert main(["tvms", "--ring-foundation", "sainsot"]) == 2
    assert "--ring-foundation = sainsot" in capsys.readouterr().err


def test_stage_figure_of_both_meshes(stage, tmp_path):
    """Paper Fig. 14 kind of picture: both meshes over the carrier rotation."""
    from planetflex.gears.tvms import mesh_stiffness_report
    from planetflex.plots.tvms_plots import plot_stage_tvms

    reps = [mesh_stiffness_report(stage, "sun_planet", REF, points_per_period=40),
            mesh_stiffness_report(stage, "ring_planet", REF, ring_foundation="internal",
                                  points_per_period=40)]
    assert reps[0].angle[-1] * reps[0].carrier_per_planet == pytest.approx(
        2 * 2 * math.pi / stage.ring.teeth, rel=1e-12)
    out = plot_stage_tvms(reps, tmp_path / "fig14.png")
    assert _png_pixels(out) == (456, 960)                    # 8 x 3.8 in at 120 dpi
    from planetflex.plots.tvms_plots import stage_tvms_figure
    lines = stage_tvms_figure(reps).axes[0].lines
    assert len(lines) == 2
    for line, rep in zip(lines, reps, strict=True):          # both meshes over carrier deg
        np.testing.assert_allclose(line.get_xdata(),
                                   np.degrees(rep.angle * rep.carrier_per_planet), rtol=1e-12)
        np.testing.assert_allclose(line.get_ydata(), rep.stiffness / 1e9, rtol=1e-12)


def test_mismatched_cutter_settings_are_refused(stage):
    """Tables built with other cutter settings than the stage's would mix two gears."""
    other = Gears.model_validate(dict(rack=dict(dedendum_coefficient=1.4)))
    with pytest.raises(ValueError, match="pass the Gears input"):
        single_pair_curve(stage, "sun_planet", other)
