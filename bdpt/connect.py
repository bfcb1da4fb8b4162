"""Connections: every strategy (s, t) of a batch, weighted by multiple importance sampling.

A path x0 .. xk of length k = s + t - 1 is built from the first s vertices of the light
subpath y and the first t of the eye subpath z (x_i = y_i for i < s, x_{k-j} = z_j):

s = 0
    the eye subpath hits a light: C*_{0,t} = α^E_t L_e(z_{t-1} -> z_{t-2});
s = 1
    next event estimation to the light vertex y0;
t = 1
    light tracing: y_{s-1} is connected to the pinhole and the contribution
    α^L_s f_s G W_e is splatted to the pixel it lands on;
otherwise
    C*_{s,t} = α^L_s f_s(y_{s-2} -> y_{s-1} -> z_{t-1}) G(y_{s-1} <-> z_{t-1})
    f_s(y_{s-1} -> z_{t-1} -> z_{t-2}) α^E_t

(Veach 1997, Sec. 10.2: the unweighted contribution C*_{s,t} = α^L_s c_{s,t} α^E_t, with
the connection factor c_{s,t} of his eq. 10.8; for s = 1 the "BSDF" at y0 is
L_e⁽¹⁾ = 1/π, for t = 1 it is W_e⁽¹⁾.) A pinhole cannot be
hit, so t = 0 does not exist. Every connection with s >= 1 and t >= 1 casts one shadow
ray; the rays of all strategies of a chunk of paths are traced in one Embree occlusion
query, and :func:`resolve` then applies the answers. All strategies but t = 1 land on the
path's own pixel, so a path leaves the film one sum for that pixel and at most kmax
splats (:func:`accumulate`).

MIS bookkeeping
---------------
With p_i the density of the path under strategy s = i (as an area density per vertex:
p_i = Π_{j<i} P_A^→(x_j) Π_{j>=i} P_A^←(x_j), light-side densities → for the first i
vertices, eye-side ← for the rest), the weights depend only on the ratios

    p_{i+1} / p_i = P_A^→(x_i) / P_A^←(x_i)            (Veach 1997, Sec. 10.2.1, eq. 10.9)

so walking from the connection outwards the ratios multiply vertex by vertex:
r_j = Π (pr / pf) over the vertices passed. The stored ``pf`` of a subpath vertex is its
own-direction density and ``pr`` the other direction's; the four densities at the
junction (of y_{s-1}, y_{s-2}, z_{t-1}, z_{t-2}) depend on the connection and are
computed here (pbrt-v3's ``MISWeight`` does the same). The balance heuristic is
w_{s,t} = p_s / Σ_i p_i = 1 / (1 + Σ_{i≠s} p_i / p_s) (Veach 1997, Sec. 9.2.2, with equal
sample counts; the paper's eq. (6)); the power heuristic squares every ratio (Veach 1997,
Sec. 9.2.4, β = 2). A strategy that would connect at a specular vertex cannot produce the path:
it is left out of the sum, and its own contribution is zero because a delta BSDF
evaluates to zero — both exactly, without a NaN. Only enabled strategies enter the sums,
so a restricted renderer (a path tracer: s <= 1; a light tracer: t = 1) is itself
unbiased.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from ._vec import dot, length, mul, scale, sub
from .bsdf import bsdf_eval, bsdf_pdf
from .camera import (
    camera_pdf_dir,
    camera_position,
    camera_project,
    camera_tuple,
)
from .geometry import SEGMENT_END, offset_origin, spheres_block
from .lights import emission_directional, emission_pdf

__all__ = ["HEURISTICS", "slot_count"]

#: Weighting heuristics: "none" returns the unweighted C*_{s,t} (for single strategies).
HEURISTICS = ("balance", "power", "none")


def slot_count(kmax: int) -> int:
    """Number of strategies (s, t) with t >= 1 and 1 <= s + t - 1 <= kmax."""
    return kmax * (kmax + 3) // 2


@jit
def connect(G, cam_array, kmax, enabled, heuristic, E, L, lo, hi, own, splat, splat_to, o32,
            d32, t32, pending, invalid):
    """Evaluate every enabled strategy of paths ``lo .. hi``.

    A contribution whose visibility is known (s = 0) is added to ``own[i]``, the path's
    sum for its own pixel. Every other one waits for its shadow ray (spheres are tested
    here, triangles later by Embree): the rays are packed as float32 for Embree, from row
    0 of ``o32, d32, t32``, path by path, and within a path by length k = s + t - 1, then
    by s; ``pending = (row, splat_index, c)`` says for each what it decides (see
    :func:`resolve`). A light-tracing contribution of (s, 1) is written to ``splat[i, s -
    1]`` and its pixel to ``splat_to[i, s - 1]`` (-1 for none) straight away, for
    :func:`resolve` to take back if blocked. Returns the number of shadow rays;
    ``invalid[i]`` counts NaN or infinite contributions, which are dropped.
    """
    cam = camera_tuple(cam_array)
    cpos = camera_position(cam)
    epos, enrm, eprim, ebeta, epf, epr, ert, edl, ewp, ecp, ecnt = E
    lpos, lnrm, lprim, lbeta, lpf, lpr, lrt, ldl, lwp, lcp, lcnt = L
    tri_mat, sph_mat = G.tri_mat, G.sph_mat
    mat_type, mat_rgb = G.mat_type, G.mat_rgb
    prim_light, light_pmf, light_area, light_le = (G.prim_light, G.light_pmf, G.light_area,
                                                   G.light_le)
    sc, sr = G.sph_c, G.sph_r
    n_tri, eps = G.n_tri, G.eps
    p_row, p_splat, p_c = pending
    ns = 0  # shadow rays packed
    for i in range(lo, hi):
        nE = ecnt[i]
        nL = lcnt[i]
        bad = 0
        sum_r = 0.0
        sum_g = 0.0
        sum_b = 0.0
        for j in range(kmax):
            splat_to[i, j] = -1
        for k in range(1, kmax + 1):
            for s in range(k + 1):
                t = k + 1 - s
                if not enabled[s, t] or s > nL or t > nE:
                    continue
                pt_pr = 0.0
                ptm_pr = 0.0
                qs_pr = 0.0
                qsm_pr = 0.0
                o = cpos
                q = cpos
                pix = -1
                shadow = False
                if s == 0:
                    # ---- the eye subpath hit a light: C*_{0,t} = α^E_t L_e
                    prim = eprim[i, t - 1]
                    li = prim_light[prim]
                    if li < 0:
                        continue
                    nz = (enrm[i, t - 1, 0], enrm[i, t - 1, 1], enrm[i, t - 1, 2])
                    w_zm = (ewp[i, t - 1, 0], ewp[i, t - 1, 1], ewp[i, t - 1, 2])
                    if dot(nz, w_zm) <= 0.0:
                        continue  # the back of a one-sided emitter
                    c = (ebeta[i, t - 1, 0] * light_le[li, 0], ebeta[i, t - 1, 1] * light_le[li, 1],
                         ebeta[i, t - 1, 2] * light_le[li, 2])
                    pt_pr = light_pmf[li] / light_area[li]
                    if t >= 3:
                        ptm_pr = emission_pdf(nz, w_zm) * ecp[i, t - 1]
                else:
                    y = (lpos[i, s - 1, 0], lpos[i, s - 1, 1], lpos[i, s - 1, 2])
                    ny = (lnrm[i, s - 1, 0], lnrm[i, s - 1, 1], lnrm[i, s - 1, 2])
                    py = lprim[i, s - 1]
                    m = tri_mat[py] if py < n_tri else sph_mat[py - n_tri]
                    mt_y = mat_type[m]
                    rgb_y = (mat_rgb[m, 0], mat_rgb[m, 1], mat_rgb[m, 2])
                    beta_y = (lbeta[i, s - 1, 0], lbeta[i, s - 1, 1], lbeta[i, s - 1, 2])
                    # towards y_{s-2} (unused for s = 1), and its area conversion
                    w_ym = (lwp[i, s - 1, 0], lwp[i, s - 1, 1], lwp[i, s - 1, 2])
                    cp_y = lcp[i, s - 1]
                    if t == 1:
                        # ---- light tracing: connect y_{s-1} to the pinhole and splat
                        pix, wc, dist, cos_c = camera_project(cam, y)
                        if pix < 0:
                            continue
                        w = scale(wc, -1.0)  # from y towards the camera
                        if s == 1:
                            f = emission_directional(ny, w)
                            fl = (f, f, f)
                        else:
                            fl = bsdf_eval(mt_y, rgb_y, ny, w_ym, w)
                        cos_y = abs(dot(ny, wc))
                        # G W_e = cos_y cos_c / d² / (A cos_c⁴) = p(ω) cos_y / d²: the
                        # camera's density for y as an area density, which MIS needs too
                        qs_pr = camera_pdf_dir(cam, cos_c) * cos_y / (dist * dist)
                        c = scale(mul(beta_y, fl), qs_pr)
                        if c[0] == 0.0 and c[1] == 0.0 and c[2] == 0.0:
                            continue
                        if s >= 2:
                            qsm_pr = bsdf_pdf(mt_y, ny, w, w_ym) * cp_y
                        o = offset_origin(eps, y, ny, w)
                        q = cpos
                    else:
                        # ---- connect y_{s-1} and z_{t-1}
                        z = (epos[i, t - 1, 0], epos[i, t - 1, 1], epos[i, t - 1, 2])
                        nz = (enrm[i, t - 1, 0], enrm[i, t - 1, 1], enrm[i, t - 1, 2])
                        pz = eprim[i, t - 1]
                        mz = tri_mat[pz] if pz < n_tri else sph_mat[pz - n_tri]
                        mt_z = mat_type[mz]
                        rgb_z = (mat_rgb[mz, 0], mat_rgb[mz, 1], mat_rgb[mz, 2])
                        w_zm = (ewp[i, t - 1, 0], ewp[i, t - 1, 1], ewp[i, t - 1, 2])
                        yz = sub(z, y)
                        inv_d = 1.0 / length(yz)
                        w = scale(yz, inv_d)  # from y towards z
                        wn = scale(w, -1.0)
                        if s == 1:
                            f = emission_directional(ny, w)
                            fl = (f, f, f)
                        else:
                            fl = bsdf_eval(mt_y, rgb_y, ny, w_ym, w)
                        fe = bsdf_eval(mt_z, rgb_z, nz, w_zm, wn)
                        cos_y = abs(dot(ny, w))
                        cos_z = abs(dot(nz, w))
                        inv_d2 = inv_d * inv_d  # as the walks convert densities
                        beta_z = (ebeta[i, t - 1, 0], ebeta[i, t - 1, 1], ebeta[i, t - 1, 2])
                        c = scale(mul(mul(beta_y, fl), mul(fe, beta_z)), cos_y * cos_z * inv_d2)
                        if c[0] == 0.0 and c[1] == 0.0 and c[2] == 0.0:
                            continue
                        if s == 1:
                            pt_pr = emission_pdf(ny, w) * cos_z * inv_d2
                        else:
                            pt_pr = bsdf_pdf(mt_y, ny, w_ym, w) * cos_z * inv_d2
                            qsm_pr = bsdf_pdf(mt_y, ny, w, w_ym) * cp_y
                        if t >= 3:
                            ptm_pr = bsdf_pdf(mt_z, nz, wn, w_zm) * ecp[i, t - 1]
                        qs_pr = bsdf_pdf(mt_z, nz, w_zm, wn) * cos_y * inv_d2
                        o = offset_origin(eps, y, ny, w)
                        q = offset_origin(eps, z, nz, wn)
                    shadow = True

                # ---- the MIS weight (module docstring; Veach 1997, eq. 10.9)
                wgt = 1.0
                if heuristic != 2:
                    total = 0.0
                    r = 1.0
                    for j in range(t - 1, 0, -1):  # z_j to the light side: (s + t - j, j)
                        if j == t - 1:
                            r *= pt_pr / epf[i, j]
                        elif j == t - 2:
                            r *= ptm_pr / epf[i, j]
                        else:
                            r *= ert[i, j]
                        if r == 0.0:
                            break  # every further strategy needs this vertex reversed too
                        d_here = False if j == t - 1 else edl[i, j]
                        if not d_here and not edl[i, j - 1] and enabled[s + t - j, j]:
                            total += r if heuristic == 0 else r * r
                    r = 1.0
                    for j in range(s - 1, -1, -1):  # y_j to the eye side: (j, s + t - j)
                        if j == s - 1:
                            r *= qs_pr / lpf[i, j]
                        elif j == s - 2:
                            r *= qsm_pr / lpf[i, j]
                        else:
                            r *= lrt[i, j]
                        if r == 0.0:
                            break
                        d_here = False if j == s - 1 else ldl[i, j]
                        d_prev = ldl[i, j - 1] if j > 0 else False
                        if not d_here and not d_prev and enabled[j, s + t - j]:
                            total += r if heuristic == 0 else r * r
                    wgt = 1.0 / (1.0 + total)  # 0 when another strategy's density is inf
                c = scale(c, wgt)
                if not (abs(c[0]) < np.inf and abs(c[1]) < np.inf and abs(c[2]) < np.inf):
                    bad += 1
                    continue
                if shadow:
                    dr = sub(q, o)  # the whole segment: Embree needs no unit direction
                    tmax = SEGMENT_END
                    if spheres_block(sc, sr, o, dr, tmax):
                        continue
                    for a in range(3):
                        o32[ns, a] = o[a]
                        d32[ns, a] = dr[a]
                    t32[ns] = tmax
                    p_row[ns] = i
                    if t == 1:
                        p_splat[ns] = s - 1
                        splat_to[i, s - 1] = pix
                        for a in range(3):
                            splat[i, s - 1, a] = c[a]
                    else:
                        p_splat[ns] = -1
                        for a in range(3):
                            p_c[ns, a] = c[a]
                    ns += 1
                else:
                    sum_r += c[0]
                    sum_g += c[1]
                    sum_b += c[2]
        own[i, 0] = sum_r
        own[i, 1] = sum_g
        own[i, 2] = sum_b
        invalid[i] = bad
    return ns


@jit
def resolve(occluded, pending, m, own, splat_to):
    """Apply Embree's answers to the ``m`` shadow rays :func:`connect` packed
    (``occluded[e] >= 0`` where blocked): ``pending = (row, splat_index, c)`` of ray ``e``
    says whose it is — a contribution ``c`` to path ``row``'s own pixel, added to
    ``own[row]`` if the ray is clear, or the splat ``splat_index`` of that path, taken
    out of the image (``splat_to`` -1) if blocked.
    """
    p_row, p_splat, p_c = pending
    for e in range(m):
        i = p_row[e]
        j = p_splat[e]
        if occluded[e] >= 0:
            if j >= 0:
                splat_to[i, j] = -1
        elif j < 0:
            own[i, 0] += p_c[e, 0]
            own[i, 1] += p_c[e, 1]
            own[i, 2] += p_c[e, 2]


@jit
def accumulate(own, splat, splat_to, pixel, first_pass, pass_of, buf):
    """Add what :func:`resolve` left of a batch to the per-pass images ``buf``, path by
    path (its own pixel, then its splats in order of s): the same order whatever the batch
    size or thread count, so a render is reproducible bit for bit."""
    for i in range(own.shape[0]):
        b = pass_of[i] - first_pass
        p = pixel[i]
        buf[b, p, 0] += own[i, 0]
        buf[b, p, 1] += own[i, 1]
        buf[b, p, 2] += own[i, 2]
        for j in range(splat_to.shape[1]):
            q = splat_to[i, j]
            if q >= 0:
                buf[b, q, 0] += splat[i, j, 0]
                buf[b, q, 1] += splat[i, j, 1]
                buf[b, q, 2] += splat[i, j, 2]
