"""Compiled pieces of the step-end solve (the time step's hot path; DESIGN.md section 4).

:class:`planetflex.solve.coupling.EngagedCoupling` solves the step end as a fixed sequence
of small array operations on the tooth pairs (P pairs of S slices, a few hundred entries).
Its BLAS products (the Schur matrix, ``dgesv``, the projections) stay in numpy; the
element-wise parts here -- the pair blocks of the active set, the contact law's trial
deflections and forces, the equation-of-motion residual -- were each six to twelve numpy
calls of a microsecond or two, i.e. dispatch, not arithmetic. Each is one compiled loop
(numba, compiled in memory once per process: ``cache=False``, see docs/ARCHITECTURE.md),
doing the same arithmetic in the same order of terms up to round-off; the integrator tests
(``tests/test_integrators_*.py``) check the results against closed forms and second methods.

Notation as in :mod:`planetflex.solve.coupling`: ``KC`` (2, P, S) slice stiffness and
damping, ``Tc`` (P, 2, S) the affine weights ``t = (1 - tau, tau)``, ``Tc6`` (P, 6, S)
their products ``t_i t_j`` and ``t_i e``, ``KS`` (P + 1, 6, 2) the pair blocks.
"""

from __future__ import annotations

from numba import njit


@njit(cache=False, nogil=True, error_model="numpy")
def assemble_pairs(KC, act, Tc6, KS):  # type: ignore[no-untyped-def]
    """Pair blocks of the active set, ``KS[p, i, j] = sum_s act[p, s] Tc6[p, i, s] KC[j, p, s]``
    for the P pairs (rows i: ``t_a t_a, t_a t_b, t_b t_a, t_b t_b, t_a e, t_b e``; columns j:
    stiffness, damping). The load pair ``KS[P]`` is not touched."""
    P, S = act.shape
    for p in range(P):
        for i in range(6):
            a0 = 0.0
            a1 = 0.0
            for s in range(S):
                if act[p, s]:
                    t = Tc6[p, i, s]
                    a0 += t * KC[0, p, s]
                    a1 += t * KC[1, p, s]
            KS[p, i, 0] = a0
            KS[p, i, 1] = a1


@njit(cache=False, nogil=True, error_model="numpy")
def trial_forces(YeJ, Tc, e, has_e, KC, DD, F, mn):  # type: ignore[no-untyped-def]
    """Deflection ``d = t . y_q - e`` and rate ``d' = t . y_v`` of every slice at the end pair
    coordinates ``YeJ`` (P, q/v, a/b) into ``DD`` (2, P, S), the trial force
    ``F = k d + c d'`` and ``mn = min(F, d)`` (the contact law carries iff ``mn > 0``)."""
    P, S = F.shape
    for p in range(P):
        qa = YeJ[p, 0, 0]
        qb = YeJ[p, 0, 1]
        va = YeJ[p, 1, 0]
        vb = YeJ[p, 1, 1]
        for s in range(S):
            ta = Tc[p, 0, s]
            tb = Tc[p, 1, s]
            d = qa * ta + qb * tb
            if has_e:
                d -= e[p, s]
            dd = va * ta + vb * tb
            DD[0, p, s] = d
            DD[1, p, s] = dd
            f = KC[0, p, s] * d + KC[1, p, s] * dd
            F[p, s] = f
            mn[p, s] = f if f < d else d


@njit(cache=False, nogil=True, error_model="numpy")
def residual_norms(Mb, YeP, h, has_e, g, dg_load, WT, scale4, qEe):  # type: ignore[no-untyped-def]
    """``(num, den, dev)`` of the step-end residual (no held slices): the force mismatch
    ``dg = M Y_end - h - g`` on every pair column (``dg_load`` on the load column ``2 P``),
    ``num = max |W dg| / d``, ``den = max |W g| / d`` (rows scaled by ``scale4[0]``,
    ``scale4[1]``) and the deviation guard ``dev = max |q_E| scale4[2]``."""
    Pt = Mb.shape[0]
    ncol = 2 * Pt
    nE = WT.shape[1]
    L = ncol - 2
    num = 0.0
    den = 0.0
    dev = 0.0
    for r in range(nE):
        a = 0.0
        b = 0.0
        for c in range(ncol):
            w = WT[c, r]
            if w != 0.0:
                p = c // 2
                i = c - 2 * p
                if c == L:
                    dgc = dg_load
                else:
                    dgc = (Mb[p, i, 0] * YeP[p, 0, 0] + Mb[p, i, 1] * YeP[p, 1, 0]
                           + Mb[p, i, 2] * YeP[p, 2, 0] + Mb[p, i, 3] * YeP[p, 3, 0])
                    if has_e:
                        dgc -= h[p, i]
                    dgc -= g[c]
                a += dgc * w
                b += g[c] * w
        a = abs(a * scale4[0, r])
        b = abs(b * scale4[1, r])
        q = abs(qEe[0, r] * scale4[2, r])
        if a > num:
            num = a
        if b > den:
            den = b
        if q > dev:
            dev = q
    return num, den, dev
