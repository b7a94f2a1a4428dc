"""Engagement of the dynamic multi-tooth mesh process (paper Eqs. 18-27, DESIGN.md 3.4).

Everything here is kinematics of the slots and slices; it is vectorised over planets,
meshes (0: sun-planet, 1: ring-planet), slots and slices, and fills preallocated arrays.

* Planet rotation relative to the carrier, counted in the direction that advances contact:
  ``vartheta_i = (zr/zp) theta_c - theta_p_i`` (theta_p_i: the planet's spin deviation).
* Slot ``l = 1..L`` (L = ceil(eps_gamma)) of planet i in mesh m has the phase
  ``phi = vartheta_i + gamma_m,i + 2 pi (l - 1)/zp`` (gamma_s,i for the sun mesh,
  gamma_r,i + gamma_sr for the ring mesh) and the position
  ``u = r_bp mod(phi, L 2 pi/zp)`` (floored modulo) of the tooth pair's leading face along the
  path of contact, measured from the start of active contact.
* Slice k at ``z_k`` (from mid face) sits at ``s_k = u - (B/2 + h z_k) tan(beta_b)``; it is in
  contact iff ``0 <= s_k <= eps_alpha p_bt``; the pair is engaged iff
  ``u in [0, (eps_alpha + eps_beta) p_bt]`` (Eqs. 26-27 with xi = eps_gamma).
* Tooth identities: the tooth pair in a slot entered the mesh at
  ``phi_entry = L (2 pi/zp) floor(phi / (L 2 pi/zp))``; its entry count
  ``c = phi_entry/(2 pi/zp) - (l - 1)`` numbers planet teeth (``1 + c`` mod zp, counter-
  clockwise) and advances the sun tooth (numbered clockwise) and the ring tooth (numbered
  counter-clockwise) from their seeds at theta_c = 0 by one per pair. An index therefore only
  changes when the slot wraps, i.e. when the pair has left the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from planetflex.gears.geometry import StageGeometry
from planetflex.gears.involute import inv as _inv_array

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

SUN, RING = 0, 1


def _inv(alpha: float) -> float:
    return float(_inv_array(alpha))


def slice_positions_z(face_width: float, slices: int) -> FloatArray:
    """Axial centres z_k of ``slices`` equal slices, from mid face, in (-B/2, B/2)."""
    return -face_width / 2 + (np.arange(slices) + 0.5) * face_width / slices


@dataclass(frozen=True)
class Engagement:
    """Slot and slice kinematics of a stage (see module docstring).

    Arrays are indexed ``[planet, mesh, slot]`` (and ``[..., slice]``).
    """

    geometry: StageGeometry
    slots: int                  # L (same for both meshes: max of ceil(eps_gamma))
    slices: int                 # Nk
    z: FloatArray               # (Nk,) slice centres from mid face
    slice_shift: FloatArray     # (Nk,) (B/2 + h z_k) tan(beta_b)
    phase: FloatArray           # (Np, 2, L) gamma + 2 pi (l-1)/zp
    path: FloatArray            # (2,) eps_alpha p_bt of each mesh
    window: FloatArray          # (2,) (eps_alpha + eps_beta) p_bt of each mesh
    seed_sun: IntArray          # (Np,) 0-based sun tooth in the planet's sun slot 1 at 0
    seed_ring: IntArray         # (Np,) 0-based ring tooth in the planet's ring slot 1 at 0
    seed_ring_offset: IntArray  # (Np,) entry count of ring slot 1 at theta_c = 0
    planet_ring_offset: IntArray  # (Np,) planet tooth (0-based) = c_ring + this
    #: +1: the drive flanks; -1: the coast flanks, seen as the drive flanks of the stage
    #: turned by pi about each planet's radial axis (:meth:`build_coast`)
    direction: int = 1

    @classmethod
    def build(cls, geo: StageGeometry, slices: int) -> Engagement:
        """Engagement of ``geo`` with ``slices`` slices per tooth."""
        zp = geo.planet.teeth
        pitch = 2 * math.pi / zp
        slots = int(max(math.ceil(geo.sun_planet.contact_ratio_total),
                        math.ceil(geo.ring_planet.contact_ratio_total)))
        z = slice_positions_z(geo.face_width, slices)
        h = geo.planet.hand
        shift = (geo.face_width / 2 + h * z) * math.tan(geo.planet.base_helix_angle)
        l_off = pitch * np.arange(slots)
        phase = np.empty((geo.planets, 2, slots))
        phase[:, SUN, :] = geo.phase_sun[:, None] + l_off[None, :]
        phase[:, RING, :] = (geo.phase_ring[:, None] + geo.phase_sun_ring) + l_off[None, :]
        meshes = (geo.sun_planet, geo.ring_planet)
        path = np.array([m.path_length for m in meshes])
        window = np.array([(m.contact_ratio_transverse + m.overlap_ratio) * m.base_pitch
                           for m in meshes])
        seed_sun, seed_ring, ring_off = _seeds(geo, slots)
        # planet tooth 1 (in sun slot 1 at theta_c = 0) sits at ring-mesh phase
        # gamma_sr_raw + gamma_si; the tooth in a ring slot of entry count c is 1 + c + k0 + d_i
        # with k0 = (gamma_sr_raw - gamma_sr)/pitch and d_i = (gamma_si - gamma_ri)/pitch
        p = geo.planet
        raw = (geo.sun_planet.roll_start[1] + geo.ring_planet.roll_start[1]) / p.base_radius - (
            math.pi + geo.sun_planet.operating_pressure_angle
            + geo.ring_planet.operating_pressure_angle + 2 * p.base_thickness_half_angle)
        k0 = int(round((raw - geo.phase_sun_ring) / pitch))
        d = np.round((geo.phase_sun - geo.phase_ring) / pitch).astype(np.int64)
        return cls(geometry=geo, slots=slots, slices=slices, z=z, slice_shift=shift,
                   phase=phase, path=path, window=window, seed_sun=seed_sun,
                   seed_ring=seed_ring, seed_ring_offset=ring_off,
                   planet_ring_offset=(k0 + d).astype(np.int64))

    @classmethod
    def build_coast(cls, geo: StageGeometry, slices: int) -> Engagement:
        """Engagement of the coast flanks (the other side of every tooth).

        Turning the stage by pi about planet i's radial axis (x, y, z) -> (x, -y, -z) maps
        it onto itself with the rotations reversed and every tooth's coast flank onto a drive
        flank. So the coast contacts are the drive contacts of that mirrored stage, whose
        planet angle is -vartheta: slot phase ``phi' = -vartheta + gamma' + 2 pi (l-1)/zp``.
        A planet tooth centred at chi crosses the sun line of action at the roll
        ``u = r_bp (K_s - chi)`` from the start of active contact, and the ring line at
        ``u = r_bp (K_r - chi)``, with ``K_s = pi + alpha_ws + psi_bp - rho_s0/r_bp`` and
        ``K_r = rho_r0/r_bp - alpha_wr - psi_bp`` (rho_*0 the planet's roll at the start of
        active contact, psi_bp its base half-thickness angle, nominal thickness: the coast
        contact of a zero-backlash mesh); mirroring chi -> -chi gives
        ``gamma' = 2 K - gamma`` for each mesh. Tooth numbers of this engagement count the
        mirrored stage's teeth and are not the real ones.
        """
        drive = cls.build(geo, slices)
        p = geo.planet
        st_nominal = p.transverse_module * (math.pi / 2 + 2 * p.profile_shift
                                             * math.tan(p.normal_pressure_angle))
        psi_b = st_nominal / (2 * p.reference_radius) + _inv(p.transverse_pressure_angle)
        rbp = p.base_radius
        k_s = (math.pi + geo.sun_planet.operating_pressure_angle + psi_b
               - geo.sun_planet.roll_start[1] / rbp)
        k_r = geo.ring_planet.roll_start[1] / rbp - geo.ring_planet.operating_pressure_angle - psi_b
        l_off = 2 * math.pi / p.teeth * np.arange(drive.slots)
        phase = np.empty_like(drive.phase)
        phase[:, SUN, :] = (2 * k_s - geo.phase_sun)[:, None] + l_off[None, :]
        phase[:, RING, :] = (2 * k_r - (geo.phase_ring + geo.phase_sun_ring))[:, None] \
            + l_off[None, :]
        return replace(drive, phase=phase, direction=-1)

    @property
    def pitch_angle(self) -> float:
        """Planet angular pitch 2 pi / zp."""
        return 2 * math.pi / self.geometry.planet.teeth

    def planet_angle(self, theta_c: float, spin_deviation: FloatArray | None = None) -> FloatArray:
        """vartheta_i = (zr/zp) theta_c - theta_p_i (rad), shape (Np,)."""
        g = self.geometry
        base = np.full(g.planets, g.ring.teeth / g.planet.teeth * theta_c)
        if spin_deviation is not None:
            base = base - spin_deviation
        return base

    def slot_phase(self, vartheta: FloatArray) -> FloatArray:
        """phi = direction vartheta_i + gamma + 2 pi (l-1)/zp, shape (Np, 2, L)."""
        return self.direction * vartheta[:, None, None] + self.phase

    def positions(self, vartheta: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """u [m] of every slot, shape (Np, 2, L), floored modulo into [0, L p_b)."""
        period = self.slots * self.pitch_angle
        phi = self.slot_phase(vartheta)
        u = np.mod(phi, period, out=out)
        u *= self.geometry.planet.base_radius
        return u

    def slice_positions(self, u: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """s_k = u - (B/2 + h z_k) tan(beta_b), shape (Np, 2, L, Nk)."""
        return np.subtract(u[..., None], self.slice_shift, out=out)

    def in_contact(self, s: FloatArray) -> NDArray[np.bool_]:
        """Slice contact flags 0 <= s_k <= eps_alpha p_bt, shape of ``s``."""
        path = self.path[None, :, None, None]
        return (s >= 0.0) & (s <= path)

    def engaged(self, u: FloatArray) -> NDArray[np.bool_]:
        """Pair engaged iff u in [0, (eps_alpha + eps_beta) p_bt], shape (Np, 2, L)."""
        return u <= self.window[None, :, None]

    def entry_count(self, vartheta: FloatArray) -> IntArray:
        """c of every slot (module docstring), shape (Np, 2, L)."""
        period = self.slots * self.pitch_angle
        phi = self.slot_phase(vartheta)
        # the small offset keeps an exact boundary (u = 0) in the new slot, as mod does
        entry = np.floor(phi / period + 1e-12) * self.slots
        c = entry - np.arange(self.slots)[None, None, :]
        return c.astype(np.int64)

    def teeth(self, vartheta: FloatArray) -> dict[str, IntArray]:
        """1-based tooth numbers in every slot: ``planet``, ``sun`` (sun mesh slots) and
        ``ring`` (ring mesh slots), each shape (Np, L)."""
        g = self.geometry
        c = self.entry_count(vartheta)
        planet_sun = np.mod(c[:, SUN, :], g.planet.teeth) + 1
        planet_ring = np.mod(c[:, RING, :] + self.planet_ring_offset[:, None], g.planet.teeth)
        sun = np.mod(self.seed_sun[:, None] + c[:, SUN, :], g.sun.teeth) + 1
        ring = np.mod(self.seed_ring[:, None] + c[:, RING, :] - self.seed_ring_offset[:, None],
                      g.ring.teeth) + 1
        return {"planet_sun": planet_sun, "planet_ring": planet_ring + 1, "sun": sun,
                "ring": ring}


def _seeds(geo: StageGeometry, slots: int) -> tuple[IntArray, IntArray, IntArray]:
    """Sun and ring teeth (0-based) in each planet's slot 1 at theta_c = 0.

    Sun: the sun tooth whose clockwise-side flank passes through planet i's sun slot-1
    contact point (u = r_bp gamma_si), numbered clockwise from sun tooth 1 (planet 1's slot 1).
    Ring: the ring tooth touched by planet i's ring slot 1 (u = r_bp mod(gamma_ri + gamma_sr,
    L 2 pi/zp)), counter-clockwise from ring tooth 1 at phi_1.
    """
    s, p, r = geo.sun, geo.planet, geo.ring
    sp, rp = geo.sun_planet, geo.ring_planet
    pitch_p = 2 * math.pi / p.teeth
    seeds_s = np.zeros(geo.planets, dtype=np.int64)
    seeds_r = np.zeros(geo.planets, dtype=np.int64)
    offs = np.zeros(geo.planets, dtype=np.int64)
    for i, psi in enumerate(geo.planet_angles):
        u = p.base_radius * geo.phase_sun[i]
        rho_s = sp.roll_start[0] - u
        chi = psi + sp.operating_pressure_angle - rho_s / s.base_radius + s.base_thickness_half_angle
        n = (geo.sun_tooth1_angle - chi) / (2 * math.pi / s.teeth)
        seeds_s[i] = int(round(n)) % s.teeth
        phi_r = geo.phase_ring[i] + geo.phase_sun_ring
        period = slots * pitch_p
        offs[i] = int(math.floor(phi_r / period + 1e-12)) * slots
        u_r = p.base_radius * float(np.mod(phi_r, period))
        rho_ring = rp.roll_start[1] - u_r + rp.length_of_line
        phi_c = psi + (-rp.operating_pressure_angle + rho_ring / r.base_radius
                       - r.base_thickness_half_angle + math.pi / r.teeth)
        m = (phi_c - geo.ring_tooth1_angle) / (2 * math.pi / r.teeth)
        seeds_r[i] = int(round(m)) % r.teeth
    return seeds_s, seeds_r, offs
