"""Mesh vectors of the multi-tooth mesh process (DESIGN.md 3.3): rigid-body invariance,
base-circle lever arms and the floating-planet axial balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planetflex.components.base import rigid_node_map
from planetflex.config import load_config
from planetflex.gearmesh.engagement import RING, SUN, Engagement
from planetflex.gearmesh.model import GearMeshModel, MeshDofs, tvms_stiffness
from planetflex.gears.geometry import stage_geometry
from planetflex.gears.tvms import single_pair_curve
from planetflex.solve.contract import SliceState

NP = 5


def _model(compiled: bool = False) -> tuple[GearMeshModel, int]:
    """Synthetic layout: sun 0-5 (global), ring 6-11 (rigid, global), planets 12.. (frames).
    ``compiled``: the tabulated TVMS, so that the compiled kernel evaluates (else the numpy
    array form with a constant stiffness)."""
    cfg = load_config()
    geo = stage_geometry(cfg.gears)
    eng = Engagement.build(geo, 8)
    zr = geo.ring.teeth
    phi = geo.ring_tooth1_angle + 2 * np.pi * np.arange(zr) / zr
    nodes = geo.ring.reference_radius * np.stack([np.cos(phi), np.sin(phi), 0 * phi], axis=1)
    ring_T = np.stack([rigid_node_map(p) for p in nodes])           # (zr, 6, 6)
    dofs = MeshDofs(sun=np.arange(6), planets=12 + np.arange(6 * NP).reshape(NP, 6),
                    ring_dofs=np.tile(np.arange(6, 12), (zr, 1)), ring_T=ring_T,
                    ring_nodes=nodes, sun_centre=np.zeros(3))
    if compiled:
        curves = (single_pair_curve(geo, "sun_planet", cfg.gears),
                  single_pair_curve(geo, "ring_planet", cfg.gears))
        model = GearMeshModel(eng, dofs, tvms_stiffness(curves, NP * eng.slots * 8))
        assert model._compiled
    else:
        model = GearMeshModel(eng, dofs, stiffness=lambda m, s, out: out.fill(1e10))
    return model, 12 + 6 * NP


def _rigid_motion(theta_c: float, n: int, t: np.ndarray, rot: np.ndarray,
                  psi: np.ndarray, a: float) -> np.ndarray:
    """Generalized coordinates of a small rigid motion (translation t, rotation rot about the
    origin) of the whole assembly: global bodies directly, planets in their frames."""
    q = np.zeros(n)
    q[0:3], q[3:6] = t, rot          # sun at the origin
    q[6:9], q[9:12] = t, rot         # ring centre at the origin
    for i, p in enumerate(psi):
        ang = p + theta_c
        c = a * np.array([math.cos(ang), math.sin(ang), 0.0])
        R = np.array([[math.cos(ang), -math.sin(ang), 0], [math.sin(ang), math.cos(ang), 0],
                      [0, 0, 1]])
        u = t + np.cross(rot, c)
        q[12 + 6 * i:15 + 6 * i] = R.T @ u
        q[15 + 6 * i:18 + 6 * i] = R.T @ rot
    return q


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("theta_c", [0.0, 1.234, 100.0])
def test_rigid_body_motion_gives_no_deflection(theta_c: float, compiled: bool) -> None:
    model, n = _model(compiled)
    st = SliceState.empty(model.n_slices, model.width)
    model.evaluate(theta_c, np.zeros(n), st)
    geo = model.engagement.geometry
    motions = [(np.array([1e-3, 0, 0]), np.zeros(3)), (np.array([0, 1e-3, 0]), np.zeros(3)),
               (np.array([0, 0, 1e-3]), np.zeros(3)), (np.zeros(3), np.array([1e-3, 0, 0])),
               (np.zeros(3), np.array([0, 1e-3, 0])), (np.zeros(3), np.array([0, 0, 1e-3]))]
    for t, rot in motions:
        q = _rigid_motion(theta_c, n, t, rot, geo.planet_angles, geo.center_distance)
        delta = np.einsum("sw,sw->s", st.V, q[st.dofs])
        assert np.max(np.abs(delta)) < 1e-12, (t, rot)


def test_lever_arms_are_base_radii() -> None:
    """Torque of a unit normal force about each centre = base radius x cos(beta_b)."""
    model, n = _model()
    st = SliceState.empty(model.n_slices, model.width)
    model.evaluate(0.3, np.zeros(n), st)
    geo = model.engagement.geometry
    cb = math.cos(geo.planet.base_helix_angle)
    V = st.V.reshape(NP, 2, model.engagement.slots, model.engagement.slices, model.width)
    np.testing.assert_allclose(np.abs(V[:, SUN, ..., 5]), geo.sun.base_radius * cb, rtol=1e-12)
    np.testing.assert_allclose(np.abs(V[:, ..., 11]), geo.planet.base_radius * cb, rtol=1e-12)
    # rigid ring: the theta_z entry after the node map is the moment about the ring centre
    np.testing.assert_allclose(np.abs(V[:, RING, ..., 5]), geo.ring.base_radius * cb, rtol=1e-12)
    # normals are unit vectors inclined by beta_b
    np.testing.assert_allclose(np.linalg.norm(V[..., 6:9], axis=-1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.abs(V[..., 8]), math.sin(geo.planet.base_helix_angle),
                               rtol=1e-12)


def test_axial_forces_on_planet_cancel() -> None:
    """Equal loads in both meshes give no net axial force on the planet (floating planet)."""
    model, _ = _model()
    nz = model._n_loc[:, 2]
    assert nz[0] == pytest.approx(-nz[1], abs=1e-15)
    # and the carrier-frame torques on the planet from both meshes are opposite in sign
    st = SliceState.empty(model.n_slices, model.width)
    model.evaluate(0.0, np.zeros(12 + 6 * NP), st)
    V = st.V.reshape(NP, 2, model.engagement.slots, model.engagement.slices, model.width)
    assert np.all(np.sign(V[:, SUN, ..., 11]) == -np.sign(V[:, RING, ..., 11]))
