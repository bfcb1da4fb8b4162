"""Eye and light subpaths as wavefronts: every path of a batch advances one vertex per
depth, and each depth is one Embree call for all eye and light rays of a chunk of paths
together.

A subpath is stored as Veach's vertices with the quantities the connections need
(Veach 1997, Sec. 10.2; the bookkeeping of pbrt-v3's ``Vertex``):

``pos``, ``nrm``, ``prim``
    position, unflipped geometric normal, primitive id (-1 for the camera z0, whose
    ``nrm`` is the optical axis);
``beta``
    α_i, the throughput of the subpath up to and including this vertex divided by its
    density: α^E_1 = 1 at the camera, α^L_1 = L_e⁽⁰⁾ / P_A(y0) = π L_e / P_A(y0) at the
    light, and α_{i+1} = α_i f_s |cos θ| / p(ω) (Veach's eqs. for α^L_i and α^E_i);
``pf``
    the area density with which the walk generated the vertex from its predecessor
    (P_A(x_i) in the subpath's own direction);
``pr``
    the area density with which the *successor* would have generated it walking the
    other way — filled in when the successor's own successor is found, since it
    depends on where the walk went next (every density is computed from vertex
    positions, exactly as the connections recompute them);
``rt``
    ``pr / pf``, the vertex's factor in the ratios of the MIS weights (kept so that
    the weights multiply instead of divide along the subpath);
``dl``
    whether the vertex scatters specularly (its pdfs are then delta factors, see
    :mod:`bdpt.bsdf`);
``wp``, ``cp``
    the unit direction to the predecessor and |cos θ| / d² at the predecessor (what
    turns a density towards the predecessor into its area density): the connections
    need both for every strategy, so they are kept rather than recomputed.

Every ray a kernel makes is packed for Embree at once, as float32, with ``tfar32`` =
:data:`~bdpt.geometry.EMBREEX_TFAR` (the start value embreex uses by itself, see
:meth:`~bdpt.geometry.Geometry.trace_hits`): a chunk's eye rays in order of subpath, then
its light rays likewise, ``rows`` naming each ray's subpath. Embree answers in that order,
which is the order the next depth takes them in, so no pass over the chunk gathers them.

Eye subpaths hold up to kmax + 1 vertices z0 .. z_kmax, light subpaths up to kmax
vertices y0 .. y_{kmax-1} (fewer when strategies are switched off); a walk stops where
its ray leaves the scene or its throughput vanishes. There is no Russian roulette: the
maximum path length kmax bounds every walk, as in the paper.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ._jit import jit
from ._vec import dot, length, mul, scale, sub
from .bsdf import DIFFUSE, bsdf_pdf, bsdf_sample, delta_factor
from .camera import (
    camera_pdf_dir,
    camera_position,
    camera_ray,
    camera_tuple,
)
from .dimensions import eye_pair, light_pair
from .geometry import EMBREEX_TFAR, closest_hit, offset_origin
from .lights import (
    emission_pdf,
    emission_sample,
    light_slot,
    sphere_surface_point,
    triangle_point,
)

__all__ = ["RayState", "Walk", "allocate"]

Walk = namedtuple("Walk", ["pos", "nrm", "prim", "beta", "pf", "pr", "rt", "dl", "wp", "cp",
                           "cnt"])
RayState = namedtuple("RayState", ["o", "d", "beta", "active"])


def allocate(n: int, vertices: int) -> tuple[Walk, RayState]:
    """Empty storage for ``n`` subpaths of up to ``vertices`` vertices."""
    walk = Walk(np.zeros((n, vertices, 3)), np.zeros((n, vertices, 3)),
                np.full((n, vertices), -1, np.int32), np.zeros((n, vertices, 3)),
                np.zeros((n, vertices)), np.zeros((n, vertices)), np.zeros((n, vertices)),
                np.zeros((n, vertices), np.bool_), np.zeros((n, vertices, 3)),
                np.zeros((n, vertices)), np.zeros(n, np.int32))
    rays = RayState(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)),
                    np.zeros(n, np.bool_))
    return walk, rays


@jit
def start(G, cam_array, pixel, u, E, ER, L, LR, max_eye, max_light, lo, hi, rows, o32, d32,
          tfar32):
    """:func:`_start` for calls from Python (the stepwise tracer, tests). The chunk kernel
    calls :func:`_start` itself, so a render compiles no Python entry point for it: the
    entry point's unboxing of a scene's and four subpaths' arrays would be most of it."""
    return _start(G, cam_array, pixel, u, E, ER, L, LR, max_eye, max_light, lo, hi, rows, o32,
                  d32, tfar32)


@jit(python=False)
def _start(G, cam_array, pixel, u, E, ER, L, LR, max_eye, max_light, lo, hi, rows, o32, d32,
           tfar32):
    """Depth 0 for paths ``lo .. hi``: the camera vertex z0 and its ray through the film
    point (dims 0, 1), the light vertex y0 (dims 2, 3) and its emission ray (dims 6, 7).

    The rays are packed for Embree as they are made (see the module docstring): every
    path has an eye ray (when eye subpaths go past z0), so path ``i``'s is row ``i - lo``,
    and the light rays follow. Returns ``(ne, m)``: ``rows[:ne]`` are eye subpaths,
    ``rows[ne:m]`` light subpaths.
    """
    cam = camera_tuple(cam_array)
    width = int(cam[12])
    c = camera_position(cam)
    axis = (cam[3], cam[4], cam[5])
    epos, enrm, eprim, ebeta, epf, epr, ert, edl, ewp, ecp, ecnt = E
    ero, erd, erbeta, eract = ER
    lpos, lnrm, lprim, lbeta, lpf, lpr, lrt, ldl, lwp, lcp, lcnt = L
    lro, lrd, lrbeta, lract = LR
    cdf, light_prim, pmf, area, le = (G.light_cdf, G.light_prim, G.light_pmf, G.light_area,
                                      G.light_le)
    p0, e1, e2, tn = G.tri_p0, G.tri_e1, G.tri_e2, G.tri_n
    sc, sr, ss = G.sph_c, G.sph_r, G.sph_sign
    n_tri, eps = G.n_tri, G.eps
    de = eye_pair(0)
    dl = light_pair(0)
    dd = light_pair(1)
    ne = hi - lo if max_eye >= 2 else 0
    m = ne
    for i in range(lo, hi):
        for a in range(3):
            epos[i, 0, a] = c[a]
            enrm[i, 0, a] = axis[a]
            ebeta[i, 0, a] = 1.0
        eprim[i, 0] = -1
        epf[i, 0] = 1.0
        epr[i, 0] = 0.0
        edl[i, 0] = False
        ecnt[i] = 1
        eract[i] = False
        if max_eye >= 2:
            d, _ = camera_ray(cam, pixel[i] % width, pixel[i] // width, u[i, de], u[i, de + 1])
            for a in range(3):
                ero[i, a] = c[a]
                erd[i, a] = d[a]
                erbeta[i, a] = 1.0  # α^E_2 = W_e⁽¹⁾ cos θ / p(ω) = 1 (camera.py)
                o32[i - lo, a] = c[a]
                d32[i - lo, a] = d[a]
            eract[i] = True
            rows[i - lo] = i
            tfar32[i - lo] = EMBREEX_TFAR

        lract[i] = False
        lcnt[i] = 0
        if max_light < 1:
            continue
        li, v = light_slot(cdf, u[i, dl])
        q = light_prim[li]
        if q < n_tri:
            p = triangle_point((p0[q, 0], p0[q, 1], p0[q, 2]), (e1[q, 0], e1[q, 1], e1[q, 2]),
                               (e2[q, 0], e2[q, 1], e2[q, 2]), v, u[i, dl + 1])
            n = (tn[q, 0], tn[q, 1], tn[q, 2])
        else:
            k = q - n_tri
            p, n = sphere_surface_point((sc[k, 0], sc[k, 1], sc[k, 2]), sr[k], ss[k], v,
                                        u[i, dl + 1])
        pdf_a = pmf[li] / area[li]
        if not (pdf_a > 0.0):
            continue
        s = np.pi / pdf_a  # α^L_1 = L_e⁽⁰⁾ / P_A(y0), L_e⁽⁰⁾ = π L_e
        for a in range(3):
            lpos[i, 0, a] = p[a]
            lnrm[i, 0, a] = n[a]
            lbeta[i, 0, a] = le[li, a] * s
        lprim[i, 0] = q
        lpf[i, 0] = pdf_a
        lpr[i, 0] = 0.0
        ldl[i, 0] = False
        lcnt[i] = 1
        if max_light >= 2:
            w, pdf_w = emission_sample(n, u[i, dd], u[i, dd + 1])
            if pdf_w > 0.0:
                o = offset_origin(eps, p, n, w)
                for a in range(3):
                    lro[i, a] = o[a]
                    lrd[i, a] = w[a]
                    # α^L_2 = α^L_1 L_e⁽¹⁾ cos θ / p(ω) = α^L_1 for cosine-weighted emission
                    lrbeta[i, a] = lbeta[i, 0, a]
                    o32[m, a] = o[a]
                    d32[m, a] = w[a]
                lract[i] = True
                rows[m] = i
                tfar32[m] = EMBREEX_TFAR
                m += 1
    return ne, m


@jit(inline="always")
def _scatter_pdf(mtype, ior, n, w_from, w_to):
    """Density of a surface vertex (normal ``n``) sending its walk towards ``w_to`` having
    arrived from ``w_from``: solid angle, or the delta factor for specular materials."""
    if mtype == DIFFUSE:
        return bsdf_pdf(mtype, n, w_from, w_to)
    return delta_factor(mtype, ior, n, w_from, w_to)


@jit(python=False)
def extend(G, cam_array, u, rows, tfar, prim_tri, bu, bv, W, R, eye, max_vertices, lo, hi,
           o32, d32, tfar32, packed):
    """One depth of the eye (``eye``) or light subpaths: turn the hits of the rays of
    subpaths ``rows[lo:hi]`` into vertices and scatter.

    ``tfar, prim_tri, bu, bv`` are Embree's answers for those rays (triangles only —
    spheres are intersected here, exactly). The densities ``pf`` of the new vertex and
    ``pr`` of the one two steps back are computed from the vertex positions, as the
    connections recompute them, so that every technique sees the same numbers.

    Each new ray is also packed for Embree at once (see the module docstring), from row
    ``packed`` on; returns the row after the last. ``rows`` may be the very array read,
    as a subpath's ray is packed at a row no later than the one its hit was read from (and
    ``tfar32`` may be ``tfar`` likewise).
    """
    cam = camera_tuple(cam_array)
    pos, nrm, vprim, vbeta, vpf, vpr, vrt, vdl, vwp, vcp, cnt = W
    ro, rd, rbeta, ract = R
    p0, e1, e2, tn, tri_mat = G.tri_p0, G.tri_e1, G.tri_e2, G.tri_n, G.tri_mat
    sc, sr, ss, sph_mat = G.sph_c, G.sph_r, G.sph_sign, G.sph_mat
    mat_type, mat_rgb, mat_ior = G.mat_type, G.mat_rgb, G.mat_ior
    n_tri, eps = G.n_tri, G.eps
    for j in range(lo, hi):
        i = rows[j]
        ract[i] = False
        o = (ro[i, 0], ro[i, 1], ro[i, 2])
        d = (rd[i, 0], rd[i, 1], rd[i, 2])
        # closest hit: Embree's triangle or a nearer sphere
        prim, p, nn = closest_hit(sc, sr, ss, p0, e1, e2, tn, n_tri, o, d, np.float64(tfar[j]),
                                  prim_tri[j], np.float64(bu[j]), np.float64(bv[j]))
        if prim < 0:
            continue
        m = tri_mat[prim] if prim < n_tri else sph_mat[prim - n_tri]
        v = cnt[i]
        prev = (pos[i, v - 1, 0], pos[i, v - 1, 1], pos[i, v - 1, 2])
        n_prev = (nrm[i, v - 1, 0], nrm[i, v - 1, 1], nrm[i, v - 1, 2])
        edge = sub(p, prev)
        inv_d = 1.0 / length(edge)
        w = scale(edge, inv_d)  # from the predecessor to the new vertex
        inv_d2 = inv_d * inv_d  # both area conversions below: one division a vertex
        # pf: the predecessor generating this vertex (solid angle, or delta factor, to area)
        if v == 1 and eye:
            # the camera's ray: z0's "normal" is the optical axis, so this is the cos θ
            # camera_project gives (the same operations on the same numbers)
            cos_c = dot(n_prev, w)
            pdf_dir = camera_pdf_dir(cam, cos_c) if cos_c > 0.0 else 0.0
        elif v == 1:
            pdf_dir = emission_pdf(n_prev, w)
        else:
            w_pp = (vwp[i, v - 1, 0], vwp[i, v - 1, 1], vwp[i, v - 1, 2])
            q_prev = vprim[i, v - 1]
            m_prev = tri_mat[q_prev] if q_prev < n_tri else sph_mat[q_prev - n_tri]
            mt_prev = mat_type[m_prev]
            pdf_dir = _scatter_pdf(mt_prev, mat_ior[m_prev], n_prev, w_pp, w)
            # pr of the vertex before: the predecessor scattering back to it, arriving
            # from here (the camera needs none: no walk reaches it)
            if not (eye and v == 2):
                rev = _scatter_pdf(mt_prev, mat_ior[m_prev], n_prev, w, w_pp)
                vpr[i, v - 2] = rev * vcp[i, v - 1]
                vrt[i, v - 2] = vpr[i, v - 2] / vpf[i, v - 2]
        pf = pdf_dir * abs(dot(nn, w)) * inv_d2
        if not (pf > 0.0 and pf < np.inf):
            continue
        beta = (rbeta[i, 0], rbeta[i, 1], rbeta[i, 2])
        for a in range(3):
            pos[i, v, a] = p[a]
            nrm[i, v, a] = nn[a]
            vbeta[i, v, a] = beta[a]
            vwp[i, v, a] = -w[a]
        vcp[i, v] = abs(dot(n_prev, w)) * inv_d2
        vprim[i, v] = prim
        vpf[i, v] = pf
        vpr[i, v] = 0.0
        vdl[i, v] = False
        cnt[i] = v + 1
        if v + 1 >= max_vertices:
            continue
        mtype = mat_type[m]
        rgb = (mat_rgb[m, 0], mat_rgb[m, 1], mat_rgb[m, 2])
        wo = scale(w, -1.0)
        dim = eye_pair(v) if eye else light_pair(v + 1)
        wi, weight, _, delta, ok = bsdf_sample(mtype, rgb, mat_ior[m], nn, wo, u[i, dim],
                                               u[i, dim + 1], eye)
        if not ok:
            continue
        beta = mul(beta, weight)
        if beta[0] == 0.0 and beta[1] == 0.0 and beta[2] == 0.0:
            continue
        vdl[i, v] = delta
        og = offset_origin(eps, p, nn, wi)
        for a in range(3):
            ro[i, a] = og[a]
            rd[i, a] = wi[a]
            rbeta[i, a] = beta[a]
            o32[packed, a] = og[a]
            d32[packed, a] = wi[a]
        ract[i] = True
        rows[packed] = i
        tfar32[packed] = EMBREEX_TFAR
        packed += 1
    return packed


@jit(inline="always")
def step(G, cam_array, u, rows, tfar, prim_tri, bu, bv, ne, m, E, ER, L, LR, max_eye,
         max_light, o32, d32, tfar32):
    """One depth of the subpaths with rays: Embree's answers for their rays (``rows[:ne]``
    eye, ``rows[ne:m]`` light) become vertices (:func:`extend`), and the next rays are
    packed as they are made, into the same buffers (see the module docstring); returns
    the next ``(ne, m)``.

    One kernel call per depth where two would do: every call from Python unpacks its
    dozens of arrays holding the GIL, which the other render threads then wait for.
    Inlined into the chunk kernel (its body is the two calls): compiled apart, its
    module would be a copy of :func:`extend`'s, optimised and compiled once more.
    """
    # the constants as NumPy scalars: a literal argument is typed as its value, and each
    # value would compile extend again
    zero = np.int64(0)
    ne_next = extend(G, cam_array, u, rows, tfar, prim_tri, bu, bv, E, ER, np.bool_(True),
                     max_eye, zero, ne, o32, d32, tfar32, zero)
    return ne_next, extend(G, cam_array, u, rows, tfar, prim_tri, bu, bv, L, LR,
                           np.bool_(False), max_light, ne, m, o32, d32, tfar32, ne_next)
