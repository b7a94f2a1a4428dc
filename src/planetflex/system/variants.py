"""Model variants from a :class:`~planetflex.config.Config`: LPM and RM (docs/system.md).

Bodies (block order): carrier, ring, planet.1 .. planet.Np, shaft (sun lumped at its node).
Springs: carrier bearings (upwind, downwind seats to ground), planet bearings (pin.i to
planet i, in the planet frame, paper Eqs. 6-9, 30), ring-hole supports (hole.k to ground,
all six DOFs, scaled per hole by ``bearings.ring_hole_scale``; holes with scale 0 or in
``bearings.disabled_ring_holes`` removed), the spline (last shaft node to
ground, not about the axis).

* LPM (Eqs. 14-15): rigid ring and carrier, one comprehensive mesh spring per sun-planet and
  ring-planet mesh along its mesh vector at the mean contact point (mid path of contact, mid
  face), stiffness ``rigid.lpm_mesh_stiffness`` (default: the mean TVMS along the flank
  normal; the ring-planet mesh with the documented internal-gear foundation term).
* RM: rigid ring and carrier with the dynamic multi-tooth mesh process (issue 4's
  :class:`planetflex.gearmesh.model.GearMeshModel` on this DOF map).

The ring and carrier slots are generic: any :class:`~planetflex.components.base.Component`
with nodes ``tooth.j``/``hole.k`` (ring, global frame) or ``input``/``upwind``/
``downwind``/``pin.i`` (carrier, carrier frame) drops in (the Craig-Bampton parts of issue 5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np

from planetflex.components.base import Component, FloatArray
from planetflex.components.beam import Material, circular_section, shaft_component
from planetflex.components.rigid import (
    MassProperties,
    annulus,
    gear_blank,
    rigid_carrier,
    rigid_planet,
    rigid_ring,
)
from planetflex.components.springs import SpringElement, direction_cosines, rotation_z
from planetflex.config.model import Config
from planetflex.errors import InputError
from planetflex.gearmesh.vectors import ring_planet_vectors, sun_planet_vectors
from planetflex.gears.geometry import StageGeometry, stage_geometry
from planetflex.gears.tvms import SinglePairCurve
from planetflex.solve.contract import DynamicProblem, MeshModel
from planetflex.system.assembly import (
    ComponentDamping,
    ConstantMesh,
    MeshSpring,
    SystemModel,
    assemble,
)
from planetflex.system.dofmap import Body, DofMap

ModelName = Literal["lpm", "rm"]

#: a rigid rolling must deflect no spring of a mesh by more than this (relative)
ROLLING_TOLERANCE = 1e-9


def shaft_of(cfg: Config, geom: StageGeometry) -> Component:
    """The sun shaft: Timoshenko beam on ``shaft.node_z`` with the sun gear blank lumped at
    ``shaft.sun_node`` and ``inertias.generator`` at the last node (aliases ``sun``, ``load``)."""
    mat = cfg.gears.material
    sec = circular_section(cfg.shaft.outer_diameter, cfg.shaft.inner_diameter, mat.poisson_ratio)
    z = list(cfg.shaft.node_z)
    j_sun = cfg.shaft.sun_node - 1
    sun = gear_blank(geom.sun.bore_radius, geom.sun.root_radius, geom.sun.tip_radius,
                     geom.face_width, mat.density)
    gen = np.zeros((6, 6))
    gen[5, 5] = cfg.inertias.generator
    lumped = {j_sun: sun.matrix()}
    lumped[len(z) - 1] = lumped.get(len(z) - 1, np.zeros((6, 6))) + gen
    return shaft_component(z, sec, Material(mat.youngs_modulus, mat.poisson_ratio, mat.density),
                           lumped=lumped, aliases={"sun": j_sun, "load": len(z) - 1})


def planet_properties(geom: StageGeometry) -> MassProperties:
    """Planet gear blank (bore to mean(root, tip), face width)."""
    p = geom.planet
    return gear_blank(p.bore_radius, p.root_radius, p.tip_radius, geom.face_width,
                      geom.material.density)


def ring_properties(cfg: Config, geom: StageGeometry) -> MassProperties:
    """Rigid ring: ``rigid.ring`` values, else the annulus mean(root, tip) .. outer radius."""
    rr = cfg.rigid.ring
    r_in = 0.5 * (geom.ring.root_radius + geom.ring.tip_radius)
    if rr.outer_radius <= geom.ring.root_radius:
        raise InputError("rigid.ring.outer_radius", rr.outer_radius,
                         f"must exceed the ring root radius {geom.ring.root_radius:.6g} m")
    a = annulus(r_in, rr.outer_radius, geom.face_width, geom.material.density)
    return MassProperties(mass=rr.mass if rr.mass is not None else a.mass,
                          diametral=rr.inertia_diametral if rr.inertia_diametral is not None
                          else a.diametral,
                          axial=rr.inertia_axial if rr.inertia_axial is not None else a.axial)


def default_carrier(cfg: Config, geom: StageGeometry) -> Component:
    """The rigid carrier of ``[rigid.carrier]``."""
    rc = cfg.rigid.carrier
    props = MassProperties(rc.mass, rc.inertia_diametral, rc.inertia_axial)
    return rigid_carrier(props, geom.planet_angles, geom.center_distance, rc.input_z,
                         rc.upwind_z, rc.downwind_z, input_inertia=cfg.inertias.carrier_input)


def hole_angles(cfg: Config) -> FloatArray:
    """Ring-hole angles (hole 1 on +X, counter-clockwise)."""
    n = cfg.bearings.ring_holes
    return 2.0 * math.pi * np.arange(n) / n


def ring_tooth_angles(geom: StageGeometry) -> FloatArray:
    """phi_j = phi_1 + 2 pi (j - 1) / zr (DESIGN.md 3.0)."""
    zr = geom.ring.teeth
    return geom.ring_tooth1_angle + 2.0 * math.pi * np.arange(zr) / zr


def default_ring(cfg: Config, geom: StageGeometry) -> Component:
    """The rigid ring with its tooth and hole master nodes."""
    rr = cfg.rigid.ring
    return rigid_ring(ring_properties(cfg, geom), geom.ring.reference_radius,
                      ring_tooth_angles(geom), rr.hole_radius, hole_angles(cfg), rr.hole_z)


def _theta_coordinate(carrier: Component) -> int:
    T = carrier.nodes["input"].T
    nz = np.flatnonzero(T[5] != 0.0)
    if nz.size != 1 or T[5, nz[0]] != 1.0:
        raise ValueError("the carrier's input node thz must be one generalized coordinate "
                         "(it is theta_c)")
    return int(nz[0])


def stage_bodies(cfg: Config, geom: StageGeometry, ring: Component | None = None,
                 carrier: Component | None = None) -> list[Body]:
    """Bodies of the stage with their rolling vectors (DESIGN.md 3.1)."""
    zs, zp, zr = geom.sun.teeth, geom.planet.teeth, geom.ring.teeth
    a = geom.center_distance
    car = carrier if carrier is not None else default_carrier(cfg, geom)
    rng = ring if ring is not None else default_ring(cfg, geom)
    for name in ("input", "upwind", "downwind", *[f"pin.{i + 1}" for i in range(geom.planets)]):
        if name not in car.nodes:
            raise ValueError(f"the carrier component has no node {name!r}")
    if car.frame != "carrier" or rng.frame != "global":
        raise ValueError("carrier must be in the carrier frame, ring in the global frame")
    bodies = [Body("carrier", "carrier", car, np.asarray(car.rotation_z, dtype=float),
                   theta_coordinate=_theta_coordinate(car)),
              Body("ring", "ring", rng, np.zeros(rng.n))]
    props = planet_properties(geom)
    for i, psi in enumerate(geom.planet_angles):
        roll = np.array([0.0, a, 0.0, 0.0, 0.0, 1.0 - zr / zp])
        bodies.append(Body(f"planet.{i + 1}", "planet", rigid_planet(i + 1, props), roll,
                           angle=float(psi),
                           origin=np.array([a * math.cos(psi), a * math.sin(psi), 0.0])))
    shaft = shaft_of(cfg, geom)
    bodies.append(Body("shaft", "sun", shaft, (1.0 + zr / zs) * shaft.rotation_z))
    return bodies


def stage_springs(cfg: Config, geom: StageGeometry) -> list[SpringElement]:
    """Bearings and supports (module docstring) with damping 2 zeta_support / omega_ref k."""
    d = cfg.damping
    cf = 2.0 * d.support_ratio / (2.0 * math.pi * d.reference_frequency_hz)
    b = cfg.bearings

    def k6(s: object) -> FloatArray:
        return np.array(s.diagonal())  # type: ignore[attr-defined]

    out = [SpringElement("carrier_upwind", ("carrier", "upwind"), None, k6(b.carrier_upwind),
                         damping=cf * k6(b.carrier_upwind)),
           SpringElement("carrier_downwind", ("carrier", "downwind"), None,
                         k6(b.carrier_downwind), damping=cf * k6(b.carrier_downwind))]
    pe = cfg.pin_errors
    for i, psi in enumerate(geom.planet_angles):
        off = np.zeros(6)
        if pe.radial:
            off[0] = pe.radial[i]
        if pe.tangential:
            off[1] = pe.tangential[i]
        out.append(SpringElement(
            f"planet_bearing.{i + 1}", (f"planet.{i + 1}", "centre"), ("carrier", f"pin.{i + 1}"),
            k6(b.planet), frame_a=np.eye(3),
            frame_b=direction_cosines(np.eye(3), rotation_z(float(psi))),
            offset=off, damping=cf * k6(b.planet)))
    disabled = set(b.disabled_ring_holes)
    scales = list(b.ring_hole_scale) or [1.0] * b.ring_holes
    for k in range(b.ring_holes):
        if k + 1 in disabled or scales[k] == 0.0:
            continue
        kh = scales[k] * k6(b.ring_hole)
        out.append(SpringElement(f"ring_hole.{k + 1}", ("ring", f"hole.{k + 1}"), None,
                                 kh, damping=cf * kh))
    out.append(SpringElement("spline", ("shaft", "load"), None, k6(b.spline),
                             damping=cf * k6(b.spline)))
    return out


def component_damping(cfg: Config) -> ComponentDamping:
    """Component damping of ``[damping]``."""
    d = cfg.damping
    f1, f2 = d.rayleigh_frequencies_hz
    return ComponentDamping(model=d.component_model, ratio=d.component_ratio,
                            omega_ref=2.0 * math.pi * d.reference_frequency_hz,
                            omegas=(2.0 * math.pi * f1, 2.0 * math.pi * f2))


def lpm_stiffness(cfg: Config, geom: StageGeometry) -> tuple[float, float]:
    """(k_sun_planet, k_ring_planet) along the flank normal [N/m] (``rigid.lpm_mesh_stiffness``)."""
    spec = cfg.rigid.lpm_mesh_stiffness
    if isinstance(spec, list):
        return float(spec[0]), float(spec[1])
    from planetflex.gears.pem import normal_stiffness
    from planetflex.gears.tvms import mean_mesh_stiffness
    bb = geom.planet.base_helix_angle
    ks = mean_mesh_stiffness(geom, "sun_planet", cfg.gears)
    kr = mean_mesh_stiffness(geom, "ring_planet", cfg.gears, ring_foundation="internal")
    return float(normal_stiffness(ks, bb)), float(normal_stiffness(kr, bb))


def lpm_mesh(cfg: Config, geom: StageGeometry) -> Callable[[DofMap], MeshModel]:
    """Factory of the LPM's constant mesh springs on a DOF map (mid path, mid face)."""
    ks, kr = lpm_stiffness(cfg, geom)
    d = cfg.damping
    cf = 2.0 * d.mesh_ratio / (2.0 * math.pi * d.reference_frequency_hz)

    def factory(dm: DofMap) -> MeshModel:
        ring = dm.body("ring").component
        if "centre" not in ring.nodes:
            raise ValueError("the LPM needs a rigid ring (node 'centre')")
        springs = []
        for i in range(geom.planets):
            vs = sun_planet_vectors(geom, i, 0.0, 0.5 * geom.sun_planet.path_length, 0.0)
            vr = ring_planet_vectors(geom, i, 0.0, 0.5 * geom.ring_planet.path_length, 0.0)
            springs.append(MeshSpring(f"sun_planet.{i + 1}", ("shaft", "sun"),
                                      (f"planet.{i + 1}", "centre"), ks, cf * ks,
                                      vs.gear[0], vs.planet[0]))
            springs.append(MeshSpring(f"ring_planet.{i + 1}", ("ring", "centre"),
                                      (f"planet.{i + 1}", "centre"), kr, cf * kr,
                                      vr.gear[0], vr.planet[0]))
        mesh = ConstantMesh(springs, dm)
        defect = mesh.rolling_defect()
        if defect > ROLLING_TOLERANCE:
            raise ValueError(f"a rigid rolling deflects the mesh springs (relative {defect:.3g}):"
                             " base radii, centre distance and pressure angles disagree")
        return mesh
    return factory


_CURVES: dict[tuple[str, str, str | None], object] = {}


def pair_curve(geom: StageGeometry, mesh: str, cfg: Config, ring_foundation: str | None
               ) -> SinglePairCurve:
    """The single-pair stiffness curve of ``mesh`` (:func:`planetflex.gears.tvms.
    single_pair_curve`), remembered for the last few gear inputs: it depends on
    ``cfg.gears`` alone, and studies and checks assemble the same gears many times with other
    supports or loads (its arrays are shared read-only)."""
    from planetflex.gears.tvms import single_pair_curve

    key = (cfg.gears.model_dump_json(), mesh, ring_foundation)
    hit = _CURVES.get(key)
    if hit is None:
        hit = single_pair_curve(geom, mesh, cfg.gears, ring_foundation=ring_foundation)
        for arr in (hit.s, hit.stiffness, hit.radius_a, hit.radius_b, *hit.parts.values()):
            arr.setflags(write=False)
        if len(_CURVES) >= 16:
            _CURVES.pop(next(iter(_CURVES)))
        _CURVES[key] = hit
    return hit  # type: ignore[return-value]


def rm_mesh(cfg: Config, geom: StageGeometry) -> Callable[[DofMap], MeshModel]:
    """Factory of the RM's multi-tooth mesh process (issue 4) on a DOF map."""
    from planetflex.gearmesh.engagement import Engagement
    from planetflex.gearmesh.model import GearMeshModel, MeshDofs, tvms_stiffness

    def factory(dm: DofMap) -> MeshModel:
        slices = cfg.gears.stiffness.slices
        eng = Engagement.build(geom, slices)
        zr = geom.ring.teeth
        sun = dm.node("shaft", "sun")
        planets = np.array([dm.block(f"planet.{i + 1}").indices for i in range(geom.planets)])
        maps = [dm.node("ring", f"tooth.{j + 1}") for j in range(zr)]
        w = max(m.indices.size for m in maps)
        ring_dofs = np.zeros((zr, w), dtype=np.intp)
        ring_T = np.zeros((zr, 6, w))
        for j, m in enumerate(maps):
            ring_dofs[j, :m.indices.size] = m.indices
            ring_dofs[j, m.indices.size:] = m.indices[0]
            ring_T[j, :, :m.indices.size] = m.T
        if sun.indices.size != 6 or np.abs(sun.T - np.eye(6)).max() > 0:
            raise ValueError("the sun node must carry its own six coordinates")
        dofs = MeshDofs(sun=sun.indices, planets=planets, ring_dofs=ring_dofs, ring_T=ring_T,
                        ring_nodes=np.array([m.position for m in maps]),
                        sun_centre=np.asarray(sun.position, dtype=float))
        ring_foundation = "internal" if "centre" in dm.body("ring").component.nodes else None
        curves = (pair_curve(geom, "sun_planet", cfg, None),
                  pair_curve(geom, "ring_planet", cfg, ring_foundation))
        capacity = geom.planets * eng.slots * slices
        d = cfg.damping
        drive = GearMeshModel(eng, dofs, tvms_stiffness(curves, capacity),
                              damping_ratio=d.mesh_ratio,
                              damping_frequency=2.0 * math.pi * d.reference_frequency_hz,
                              errors=tooth_error_tables(cfg, geom))
        if not cfg.solver.coast_flanks:
            return drive
        from planetflex.gearmesh.flanks import TwoFlankMesh
        from planetflex.gears.backlash import stage_backlash

        coast = GearMeshModel(Engagement.build_coast(geom, slices), dofs,
                              tvms_stiffness(curves, capacity), damping_ratio=d.mesh_ratio,
                              damping_frequency=2.0 * math.pi * d.reference_frequency_hz,
                              flank="coast", gap=stage_backlash(geom))
        return TwoFlankMesh(drive, coast)
    return factory


def tooth_error_tables(cfg: Config, geom: StageGeometry) -> tuple[FloatArray, ...] | None:
    """``tooth_errors`` as the mesh model's tables (sun, ring, planet sun flanks, planet ring
    flanks), zeros where a list is empty; None without errors."""
    te = cfg.tooth_errors
    if not te.any:
        return None
    npl, zp = geom.planets, geom.planet.teeth

    def table(v: list[float] | list[list[float]], shape: tuple[int, ...]) -> FloatArray:
        return np.asarray(v, dtype=float).reshape(shape) if v else np.zeros(shape)

    return (table(te.sun, (geom.sun.teeth,)), table(te.ring, (geom.ring.teeth,)),
            table(te.planet_sun_flank, (npl, zp)), table(te.planet_ring_flank, (npl, zp)))


def build_system(cfg: Config, model: ModelName = "lpm", ring: Component | None = None,
                 carrier: Component | None = None,
                 mesh: Callable[[DofMap], MeshModel] | None = None) -> SystemModel:
    """Assemble the LPM or RM of ``cfg`` (module docstring). ``mesh`` overrides the mesh
    model factory (default: constant springs for the LPM, the multi-tooth process for RM)."""
    geom = stage_geometry(cfg.gears)
    dm = DofMap(stage_bodies(cfg, geom, ring, carrier))
    if model == "lpm" and mesh is None and cfg.tooth_errors.any:
        raise InputError("tooth_errors", "given", "the LPM has one constant spring per mesh "
                         "and no teeth; tooth errors need --model rm or rfcdm")
    factory = mesh if mesh is not None else (lpm_mesh(cfg, geom) if model == "lpm"
                                             else rm_mesh(cfg, geom))
    info: dict[str, object] = {
        "geometry": geom, "planet_angles": np.asarray(geom.planet_angles, dtype=float),
        "center_distance": geom.center_distance,
        "radii": {"sun": geom.sun.reference_radius, "planet": geom.planet.reference_radius,
                  "ring": geom.ring.reference_radius},
    }
    return assemble(model, dm, stage_springs(cfg, geom), component_damping(cfg),
                    load=("shaft", "load"), mesh=factory, info=info)


def dynamic_problem(cfg: Config, model: ModelName = "rm",
                    mesh: Callable[[DofMap], MeshModel] | None = None) -> DynamicProblem:
    """The :class:`~planetflex.solve.contract.DynamicProblem` of ``cfg`` with its loads
    (``planetflex.system.loads``: the input torque profile and the speed-torque law)."""
    from planetflex.system.loads import load_law, torque_profile
    system = build_system(cfg, model, mesh=mesh)
    zs, zr = cfg.gears.sun.teeth, cfg.gears.ring.teeth
    return system.problem(torque_profile(cfg.loads), load_law(cfg.loads, zs, zr))


def flexible_components(cfg: Config, geom: StageGeometry | None = None
                        ) -> tuple[Component, Component]:
    """The condensed (Craig-Bampton) ring and carrier of ``cfg`` as components (issue 5),
    from the disk cache when it holds them; ring tooth 1 at ``ring_tooth1_angle``."""
    from planetflex.fe.component import to_component
    from planetflex.fe.part import condensed_part

    g = geom if geom is not None else stage_geometry(cfg.gears)
    ring = to_component(condensed_part(cfg, "ring", g.ring_tooth1_angle))
    carrier = to_component(condensed_part(cfg, "carrier"))
    return ring, carrier


def build_rfcdm(cfg: Config) -> SystemModel:
    """The rigid-flexible coupling model: the RM with the condensed ring and carrier in the
    ring and carrier slots (the multi-tooth mesh process acts on the ring-tooth masters)."""
    ring, carrier = flexible_components(cfg)
    system = build_system(cfg, "rm", ring=ring, carrier=carrier)
    return SystemModel(**{**system.__dict__, "name": "rfcdm"})
