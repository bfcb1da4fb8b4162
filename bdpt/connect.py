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
junction (of y_{s-1}, y_{s-2}, z_{t-1}, z_{t-2}) depend on the connection (pbrt-v3's
``MISWeight`` recomputes them the same way). The balance heuristic is
w_{s,t} = p_s / Σ_i p_i = 1 / (1 + Σ_{i≠s} p_i / p_s) (Veach 1997, Sec. 9.2.2, with equal
sample counts; the paper's eq. (6)); the power heuristic squares every ratio (Veach 1997,
Sec. 9.2.4, β = 2). A strategy that would connect at a specular vertex cannot produce the
path: it is left out of the sum, and its own contribution is zero — both exactly, without
a NaN. Only enabled strategies enter the sums, so a restricted renderer (a path tracer:
s <= 1; a light tracer: t = 1) is itself unbiased.

Of the four junction densities, two do not depend on the connection at all. The only
non-specular surface is the Lambertian, whose density of a direction depends on the other
direction only through its side of the surface, and a connection contributes only from
the side its predecessor lies on: the density with which z_{t-1} would send the walk on
to z_{t-2} is |cos θ| / π towards z_{t-2} (the cosine emission of a light, for s = 0, is
the same), and likewise at y_{s-1}. The other two are the connection's own: both are
G / π for a connection of two surface vertices (|cos θ_y| / π |cos θ_z| / d², either
way), the light's area density for s = 0 and the camera's for t = 1. So the weight of
(s, t) is 1 / (1 + P^β (E_{k, t-1} + L_{k, s-1})) with P that connection density, where
E_{k,v} is the eye-side sum divided by P^β for strategies of length k connecting at z_v,
and L_{k,a} the light-side one at y_a (a side without vertices adds nothing). Both
depend on the subpaths alone; each is a Horner sum outwards from the subpath's start,
S_u = rt_u^β (c_u + S_{u-1}) with c_u whether the strategy it stands for counts (the
recursive form of van Antwerpen 2011 and Georgiev 2012), finished with the junction's
two terms. The sums differ from the walk's only in rounding.

Vectorised evaluation
---------------------
A chunk is connected in blocks of :data:`BLOCK` paths. The vertices of a block are first
laid out field by field, one row of :data:`BLOCK` paths each, with what the connections
need of them (position, normal, α f_s, which side they connect from, densities); then
E and L are computed row by row, and every strategy is one loop over the block's paths
with no branch on the data in it, which the compiler turns into SIMD instructions. The
rows are addressed at offsets fixed at compile time, which is what lets it prove that
the loops' stores do not overlap their loads. Each strategy's shadow rays are then packed
in path order, so each path's contributions reach its pixel in the order of (k, s),
however the paths are cut into chunks and blocks.

References
----------
.. [1] E. Veach, "Robust Monte Carlo Methods for Light Transport Simulation", PhD thesis,
   Stanford University, 1997, Chapters 9 and 10.
.. [2] D. van Antwerpen, "Recursive MIS computation for streaming BDPT on the GPU",
   technical report, Delft University of Technology, 2011.
.. [3] I. Georgiev, "Implementing vertex connection and merging", technical report,
   Saarland University, 2012.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .bsdf import DIFFUSE
from .camera import _POS, camera_pdf_dir, camera_project, camera_tuple
from .geometry import SEGMENT_END

__all__ = ["BLOCK", "HEURISTICS", "scratch_size", "slot_count"]

#: Weighting heuristics: "none" returns the unweighted C*_{s,t} (for single strategies).
HEURISTICS = ("balance", "power", "none")

#: Paths connected together: the rows of one block of them stay in the core's caches.
BLOCK = 256
_ROW = BLOCK + 8  # one row's length: rows 2112 bytes apart, never a multiple of 4 KiB

_INV_PI = 1.0 / math.pi

# the fields of a vertex, one row each (_vertex_rows): position, normal, α f_s (for an
# emitter y0, α L_e⁽¹⁾; zero where no connection can be made), the side of the surface
# its predecessor lies on (+1, -1; 0 where no connection can be made), pf, rt = pr / pf,
# whether it scatters specularly, the density of its predecessor from it as an area
# density, and for eye vertices on a light α L_e towards the predecessor and the light's
# area density (0 elsewhere)
_PX, _NX, _FX, _SIDE, _PF, _RT, _DL, _PB, _LX, _PL = 0, 3, 6, 9, 10, 11, 12, 13, 14, 17
_F = 18
# the fields zeroed for a vertex past its subpath's end, which makes it connect nowhere and
# keeps its sums finite (with pf = 1); its position and normal are read but never used
_DEAD = (_FX, _FX + 1, _FX + 2, _SIDE, _RT, _DL, _PB, _LX, _LX + 1, _LX + 2, _PL)
_V = _F * _ROW  # one vertex's rows

# the work rows: a strategy's results (contribution, shadow segment, what to do, pixel),
# the path's own-pixel sum of the s = 0 contributions, the invalid count, and the two
# Horner sums of _mis_sums
_OC, _OO, _OD, _OFLAG, _OPIX, _SUM, _BAD, _ACC = 0, 3, 6, 9, 10, 11, 14, 15
_WORK = 17
_SKIP, _RAY, _INVALID = 0.0, 1.0, 2.0  # a strategy's flag per path


def slot_count(kmax: int) -> int:
    """Number of strategies (s, t) with t >= 1 and 1 <= s + t - 1 <= kmax."""
    return kmax * (kmax + 3) // 2


@jit(python=False)
def _scratch_layout(kmax):
    """Where the parts of :func:`connect`'s scratch start: a block's eye vertices, the L
    and E sums, the work rows, then the end (the light vertices come first, at 0)."""
    ve = kmax * _V  # y0 .. y_{kmax-1}
    tl = ve + (kmax + 1) * _V  # z0 .. z_kmax
    te = tl + (kmax + 1) * kmax * _ROW
    work = te + (kmax + 1) * (kmax + 1) * _ROW
    return ve, tl, te, work, work + _WORK * _ROW


def scratch_size(kmax: int) -> int:
    """Length of the float64 scratch :func:`connect` needs for ``kmax``: the rows of a
    block's eye and light vertices, of its E and L sums and of its work."""
    return _scratch_layout.py_func(kmax)[-1]


@jit
def connect(G, cam_array, kmax, enabled, heuristic, E, L, lo, hi, own, splat, splat_to, o32,
            d32, t32, pending, invalid, scratch):
    """:func:`_connect` for calls from Python (the stepwise tracer, tests). The chunk
    kernel calls :func:`_connect` itself, so a render compiles no Python entry point for
    it."""
    return _connect(G, cam_array, kmax, enabled, heuristic, E, L, lo, hi, own, splat,
                    splat_to, o32, d32, t32, pending, invalid, scratch)


@jit(python=False)
def _connect(G, cam_array, kmax, enabled, heuristic, E, L, lo, hi, own, splat, splat_to, o32,
             d32, t32, pending, invalid, scratch):
    """Evaluate every enabled strategy of paths ``lo .. hi``.

    A contribution whose visibility is known (s = 0) is added to ``own[i]``, the path's
    sum for its own pixel. Every other one waits for its shadow ray (spheres are tested
    here, triangles later by Embree): the rays are packed as float32 for Embree, from row
    0 of ``o32, d32, t32``, block by block (see the module docstring), within a block by
    length k = s + t - 1, then by s, then by path; ``pending = (row, splat_index, c)``
    says for each what it decides (see :func:`resolve`). A light-tracing contribution of
    (s, 1) is written to ``splat[i, s - 1]`` and its pixel to ``splat_to[i, s - 1]`` (-1
    for none) straight away, for :func:`resolve` to take back if blocked. ``scratch`` is
    float64 storage of :func:`scratch_size` (``kmax``). Returns the number of shadow rays;
    ``invalid[i]`` counts NaN or infinite contributions, which are dropped.
    """
    cam = camera_tuple(cam_array)
    nL_max = kmax  # light vertices y0 .. y_{kmax-1}
    nE_max = kmax + 1  # eye vertices z0 .. z_kmax
    ve, tl, te, wk, end = _scratch_layout(kmax)
    VL, VE, TL, TE, work = (scratch[:ve], scratch[ve:tl], scratch[tl:te], scratch[te:wk],
                            scratch[wk:end])
    mis = heuristic != 2
    power = heuristic == 1
    # the vertices the subpaths have room for (fewer when strategies are switched off)
    nE = min(nE_max, E.pos.shape[1])
    nL = min(nL_max, L.pos.shape[1])
    ns = np.int64(0)  # a literal 0 would type _pack's first call apart from the others
    for b0 in range(lo, hi, BLOCK):
        n = min(hi, b0 + BLOCK) - b0
        _vertex_rows(G, E, b0, n, nE, VE, np.bool_(True))  # not literals: one signature
        _vertex_rows(G, L, b0, n, nL, VL, np.bool_(False))
        for r in range(_SUM * _ROW, (_BAD + 1) * _ROW):
            work[r] = 0.0
        for i in range(b0, b0 + n):
            for j in range(kmax):
                splat_to[i, j] = -1
        if mis:
            _mis_sums(kmax, enabled, power, nE, nL, VE, VL, TE, TL, n, work)
        for k in range(1, kmax + 1):
            for s in range(k + 1):
                t = k + 1 - s
                if not enabled[s, t] or s > nL or t > nE:
                    continue
                if s == 0:
                    v = t - 1
                    _hit_light(VE[v * _V:(v + 1) * _V],
                               TE[(k * nE_max + v) * _ROW:(k * nE_max + v + 1) * _ROW],
                               power, mis, n, work)
                    continue
                a = s - 1
                y = VL[a * _V:(a + 1) * _V]
                tl = TL[(k * nL_max + a) * _ROW:(k * nL_max + a + 1) * _ROW]
                if t == 1:
                    _to_camera(y, tl, cam, power, mis, G.eps, n, work)
                else:
                    v = t - 1
                    _join(y, VE[v * _V:(v + 1) * _V],
                          TE[(k * nE_max + v) * _ROW:(k * nE_max + v + 1) * _ROW], tl, power,
                          mis, G.eps, n, work)
                for q in range(G.sph_r.shape[0]):
                    _sphere_blocks(G.sph_c[q, 0], G.sph_c[q, 1], G.sph_c[q, 2], G.sph_r[q], n,
                                   work)
                ns = _pack(work, b0, n, s, t, ns, o32, d32, t32, pending, splat, splat_to)
        for i in range(n):
            own[b0 + i, 0] = work[(_SUM + 0) * _ROW + i]
            own[b0 + i, 1] = work[(_SUM + 1) * _ROW + i]
            own[b0 + i, 2] = work[(_SUM + 2) * _ROW + i]
            invalid[b0 + i] = np.int32(work[_BAD * _ROW + i])
    return ns


@jit(python=False)
def _vertex_rows(G, W, b0, n, nV, rows, eye):
    """Lay the first ``nV`` vertices of subpaths ``b0 .. b0 + n`` of ``W`` out as rows
    (the module's fields); vertices past a subpath's end get rows that connect nowhere.

    ``eye``: the eye subpaths, whose z0 (the pinhole) connects nowhere too and whose
    vertices on a light also get α L_e and the light's area density; else the light
    subpaths, whose y0 emits from its front: Veach's L_e⁽¹⁾(y0 -> w) is 1/π in front of a
    diffuse emitter and 0 behind it.
    """
    pos, nrm, prim, beta, pf, _, rt, dl, wp, cp, cnt = W
    tri_mat, sph_mat, n_tri = G.tri_mat, G.sph_mat, G.n_tri
    mat_type, mat_rgb = G.mat_type, G.mat_rgb
    prim_light, light_pmf, light_area, light_le = (G.prim_light, G.light_pmf, G.light_area,
                                                   G.light_le)
    for c in range(n):
        i = b0 + c
        for v in range(nV):
            R = v * _V + c
            if v >= cnt[i] or (eye and v == 0):
                for f in _DEAD:
                    rows[R + f * _ROW] = 0.0
                rows[R + _PF * _ROW] = 1.0
                continue
            rows[R + _DL * _ROW] = 1.0 if dl[i, v] else 0.0
            if v == 0:  # y0, on its light
                side, pb = 1.0, 0.0
                fr = beta[i, 0, 0] * _INV_PI
                fg = beta[i, 0, 1] * _INV_PI
                fb = beta[i, 0, 2] * _INV_PI
            else:
                q = prim[i, v]
                m = tri_mat[q] if q < n_tri else sph_mat[q - n_tri]
                side, fr, fg, fb, pb = _surface(
                    mat_type[m], (mat_rgb[m, 0], mat_rgb[m, 1], mat_rgb[m, 2]),
                    (nrm[i, v, 0], nrm[i, v, 1], nrm[i, v, 2]),
                    (beta[i, v, 0], beta[i, v, 1], beta[i, v, 2]),
                    (wp[i, v, 0], wp[i, v, 1], wp[i, v, 2]), cp[i, v], not eye)
            for a in range(3):
                rows[R + (_PX + a) * _ROW] = pos[i, v, a]
                rows[R + (_NX + a) * _ROW] = nrm[i, v, a]
            rows[R + _FX * _ROW] = fr
            rows[R + (_FX + 1) * _ROW] = fg
            rows[R + (_FX + 2) * _ROW] = fb
            rows[R + _SIDE * _ROW] = side
            rows[R + _PF * _ROW] = pf[i, v]
            rows[R + _RT * _ROW] = rt[i, v]
            rows[R + _PB * _ROW] = pb
            if not eye:
                continue
            li = prim_light[prim[i, v]]
            cos_p = (nrm[i, v, 0] * wp[i, v, 0] + nrm[i, v, 1] * wp[i, v, 1]
                     + nrm[i, v, 2] * wp[i, v, 2])
            if li >= 0 and cos_p > 0.0:  # on a light, seen from its front
                for a in range(3):
                    rows[R + (_LX + a) * _ROW] = beta[i, v, a] * light_le[li, a]
                rows[R + _PL * _ROW] = light_pmf[li] / light_area[li]
                # the emission density of the predecessor (cosine-weighted, as emitted)
                rows[R + _PB * _ROW] = cos_p * _INV_PI * cp[i, v]
            else:
                for a in range(3):
                    rows[R + (_LX + a) * _ROW] = 0.0
                rows[R + _PL * _ROW] = 0.0


@jit(inline="always")
def _surface(mtype, rgb, n, beta, wp, cp, beta_first):
    """A surface vertex's side, α f_s and density of its predecessor (Lambertian; zeros
    for a specular vertex, which no connection can use). Scalars and tuples only: an
    array argument would cost a reference count a call."""
    if mtype != DIFFUSE:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    cos_p = n[0] * wp[0] + n[1] * wp[1] + n[2] * wp[2]
    side = 1.0 if cos_p > 0.0 else (-1.0 if cos_p < 0.0 else 0.0)
    f0 = rgb[0] * _INV_PI
    f1 = rgb[1] * _INV_PI
    f2 = rgb[2] * _INV_PI
    # the products in the order the unweighted contribution multiplies them (α^L f, f α^E)
    if beta_first:
        fr, fg, fb = beta[0] * f0, beta[1] * f1, beta[2] * f2
    else:
        fr, fg, fb = f0 * beta[0], f1 * beta[1], f2 * beta[2]
    return side, fr, fg, fb, abs(cos_p) * _INV_PI * cp


@jit(inline="always")
def _mis_sums(kmax, enabled, power, nE, nL, VE, VL, TE, TL, n, work):
    """E_{k,v} into ``TE`` and L_{k,a} into ``TL``, row by row, for the first ``nE``
    eye and ``nL`` light vertices (the module docstring: the walk of Veach's eq. 10.9 from
    the connection outwards, summed from the start); two work rows hold the sums."""
    acc_a = work[_ACC * _ROW:(_ACC + 1) * _ROW]  # S_{v-1}
    acc_b = work[(_ACC + 1) * _ROW:(_ACC + 2) * _ROW]  # S_{v-2}
    for k in range(1, kmax + 1):
        # eye side: strategies (k - v, v + 1) connect at z_v, v = 1 .. k (z0 connects
        # nowhere), so enabled[s, t] is the eye side's on[t, s]
        _side_sums(k, enabled, np.bool_(True), nE, kmax + 1, VE, TE, power, acc_a, acc_b, n)
        # light side: strategies (a + 1, k - a) connect at y_a, a = 0 .. k - 1
        _side_sums(k, enabled, np.bool_(False), nL, kmax, VL, TL, power, acc_a, acc_b, n)


@jit(python=False)
def _side_sums(k, enabled, eye, count, n_max, V, T, power, acc_a, acc_b, n):
    """One side's sums for the strategies of length ``k`` connecting at its vertices
    ``j = first ..`` (of the ``count`` it has rows for; ``T`` holds ``n_max`` rows a
    length): ``on[m, k + 1 - m]`` is whether the strategy of length ``k`` that takes
    ``m`` vertices from this side is enabled, ``enabled`` for the light side and its
    transpose for the eye side (``eye``: first = 1, as z0 connects nowhere), indexed
    here rather than passed transposed, which would type the kernel a second time."""
    first = 1 if eye else 0
    for c in range(n):
        acc_a[c] = 0.0
        acc_b[c] = 0.0
    for j in range(first, min(k + first, count)):
        has1, has2 = j >= first + 1, j >= first + 2
        on1 = enabled[k + 1 - j, j] if eye else enabled[j, k + 1 - j]
        on2 = has1 and (enabled[k + 2 - j, j - 1] if eye else enabled[j - 1, k + 2 - j])
        _side_row(V[j * _V:(j + 1) * _V], V[max(j - 1, 0) * _V:(max(j - 1, 0) + 1) * _V],
                  V[max(j - 2, 0) * _V:(max(j - 2, 0) + 1) * _V], has1, has2, on1, on2,
                  power, acc_a, acc_b, T[(k * n_max + j) * _ROW:(k * n_max + j + 1) * _ROW],
                  n)


@jit(inline="always")
def _side_row(x, x1, x2, has1, has2, on1, on2, power, acc_a, acc_b, out, n):
    """One side's sum for a connection at vertex ``x`` (its predecessors ``x1``, ``x2``
    where ``has1``, ``has2``; ``on1``, ``on2`` whether the strategies connecting one and
    two vertices further out are enabled), then the Horner step of the sums past it
    (``acc_a``, the sum up to the predecessor, becomes the sum up to ``x``; ``acc_b`` the
    one before)."""
    for c in range(n):
        dl1 = x1[_DL * _ROW + c] if has1 else 0.0
        dl2 = x2[_DL * _ROW + c] if has2 else 0.0
        # the junction term of the strategy connecting one vertex further out
        one = 1.0 if on1 and dl1 == 0.0 else 0.0
        inner = 0.0
        if has1:
            r2 = x[_PB * _ROW + c] / x1[_PF * _ROW + c]
            if power:
                r2 = r2 * r2
            two = 1.0 if on2 and dl1 == 0.0 and dl2 == 0.0 else 0.0
            # a zero ratio zeroes every term past it, even beside an infinite one
            inner = 0.0 if r2 == 0.0 else r2 * (two + acc_b[c])
        pf = x[_PF * _ROW + c]
        if power:
            pf = pf * pf
        out[c] = (one + inner) / pf
        # the sum past the junction, now up to x
        rt = x[_RT * _ROW + c]
        if power:
            rt = rt * rt
        # the strategy connecting one vertex further out, from past the junction now
        on = 1.0 if on1 and x[_DL * _ROW + c] == 0.0 and dl1 == 0.0 else 0.0
        acc_b[c] = acc_a[c]
        acc_a[c] = 0.0 if rt == 0.0 else rt * (on + acc_a[c])


@jit(python=False)
def _hit_light(z, te, power, mis, n, work):
    """s = 0: the eye vertex ``z`` on a light adds α^E L_e, weighted, to its path's sum."""
    for c in range(n):
        pl = z[_PL * _ROW + c]
        cr = z[(_LX + 0) * _ROW + c]
        cg = z[(_LX + 1) * _ROW + c]
        cb = z[(_LX + 2) * _ROW + c]
        wgt = 1.0
        if mis:
            p = pl * pl if power else pl
            wgt = 1.0 / (1.0 + p * te[c])  # 0 when another strategy's density is inf
        cr *= wgt
        cg *= wgt
        cb *= wgt
        finite = abs(cr) < np.inf and abs(cg) < np.inf and abs(cb) < np.inf
        use = pl > 0.0
        work[_BAD * _ROW + c] += 1.0 if use and not finite else 0.0
        add = use and finite
        work[(_SUM + 0) * _ROW + c] += cr if add else 0.0
        work[(_SUM + 1) * _ROW + c] += cg if add else 0.0
        work[(_SUM + 2) * _ROW + c] += cb if add else 0.0


@jit(inline="always")
def _result(cr, cg, cb, wgt, some, ox, oy, oz, qx, qy, qz):
    """A strategy's work rows for one path (_OC .. _OFLAG): the weighted contribution, the
    shadow segment from o to q, and whether to cast it (invalid where not finite)."""
    cr *= wgt
    cg *= wgt
    cb *= wgt
    finite = abs(cr) < np.inf and abs(cg) < np.inf and abs(cb) < np.inf
    flag = (_RAY if finite else _INVALID) if some else _SKIP
    return cr, cg, cb, ox, oy, oz, qx - ox, qy - oy, qz - oz, flag


@jit(python=False)
def _join(y, z, te, tl, power, mis, eps, n, work):
    """s >= 1, t >= 2: connect the light vertex ``y`` and the eye vertex ``z`` of every
    path; the contribution, its shadow segment and flag go to the work rows."""
    for c in range(n):
        yx = y[(_PX + 0) * _ROW + c]
        yy = y[(_PX + 1) * _ROW + c]
        yz = y[(_PX + 2) * _ROW + c]
        zx = z[(_PX + 0) * _ROW + c]
        zy = z[(_PX + 1) * _ROW + c]
        zz = z[(_PX + 2) * _ROW + c]
        nyx = y[(_NX + 0) * _ROW + c]
        nyy = y[(_NX + 1) * _ROW + c]
        nyz = y[(_NX + 2) * _ROW + c]
        nzx = z[(_NX + 0) * _ROW + c]
        nzy = z[(_NX + 1) * _ROW + c]
        nzz = z[(_NX + 2) * _ROW + c]
        dx = zx - yx
        dy = zy - yy
        dz = zz - yz
        inv_d = 1.0 / math.sqrt(dx * dx + dy * dy + dz * dz)
        wx = dx * inv_d  # from y towards z
        wy = dy * inv_d
        wz = dz * inv_d
        cy = nyx * wx + nyy * wy + nyz * wz
        cz = nzx * wx + nzy * wy + nzz * wz
        # both BSDFs see the connection from their predecessors' side
        ok = cy * y[_SIDE * _ROW + c] > 0.0 and cz * z[_SIDE * _ROW + c] < 0.0
        g = abs(cy) * abs(cz) * (inv_d * inv_d)
        g = g if ok else 0.0
        cr = y[(_FX + 0) * _ROW + c] * z[(_FX + 0) * _ROW + c] * g
        cg = y[(_FX + 1) * _ROW + c] * z[(_FX + 1) * _ROW + c] * g
        cb = y[(_FX + 2) * _ROW + c] * z[(_FX + 2) * _ROW + c] * g
        some = cr != 0.0 or cg != 0.0 or cb != 0.0
        wgt = 1.0
        if mis:
            p = g * _INV_PI  # both junction densities (module docstring)
            if power:
                p = p * p
            wgt = 1.0 / (1.0 + p * (te[c] + tl[c]))
        ey = eps if cy > 0.0 else -eps
        ez = eps if cz < 0.0 else -eps
        r = _result(cr, cg, cb, wgt, some, yx + ey * nyx, yy + ey * nyy, yz + ey * nyz,
                    zx + ez * nzx, zy + ez * nzy, zz + ez * nzz)
        for f in range(_OFLAG + 1):
            work[f * _ROW + c] = r[f]


@jit(python=False)
def _to_camera(y, tl, cam, power, mis, eps, n, work):
    """t = 1: connect the light vertex ``y`` of every path to the pinhole (its pixel to
    the work rows too, -1 outside the film)."""
    px, py, pz = cam[_POS], cam[_POS + 1], cam[_POS + 2]
    for c in range(n):
        yx = y[(_PX + 0) * _ROW + c]
        yy = y[(_PX + 1) * _ROW + c]
        yz = y[(_PX + 2) * _ROW + c]
        nyx = y[(_NX + 0) * _ROW + c]
        nyy = y[(_NX + 1) * _ROW + c]
        nyz = y[(_NX + 2) * _ROW + c]
        pix, wc, dist, cos_c = camera_project(cam, (yx, yy, yz))
        wx, wy, wz = wc  # from the pinhole towards y
        seen = pix >= 0
        # towards the camera, y's BSDF (or L_e⁽¹⁾) is seen from its predecessor's side
        cy = -(nyx * wx + nyy * wy + nyz * wz)
        ok = seen and cy * y[_SIDE * _ROW + c] > 0.0
        # G W_e = p(ω) cos_y / d², the camera's density for y as an area density
        cos_y = abs(nyx * wx + nyy * wy + nyz * wz)
        qs = camera_pdf_dir(cam, cos_c) * cos_y / (dist * dist)
        qs = qs if ok else 0.0
        cr = y[(_FX + 0) * _ROW + c] * qs
        cg = y[(_FX + 1) * _ROW + c] * qs
        cb = y[(_FX + 2) * _ROW + c] * qs
        some = seen and (cr != 0.0 or cg != 0.0 or cb != 0.0)
        wgt = 1.0
        if mis:
            p = qs * qs if power else qs
            wgt = 1.0 / (1.0 + p * tl[c])
        ey = eps if cy > 0.0 else -eps
        r = _result(cr, cg, cb, wgt, some, yx + ey * nyx, yy + ey * nyy, yz + ey * nyz,
                    px, py, pz)
        for f in range(_OFLAG + 1):
            work[f * _ROW + c] = r[f]
        work[_OPIX * _ROW + c] = np.float64(pix if ok else -1)


@jit  # tests call it from Python
def _sphere_blocks(cx, cy, cz, r, n, work):
    """Drop the shadow rays of the work rows that the sphere (centre, radius) blocks
    (:func:`~bdpt.geometry.ray_sphere` on the segment, without branches)."""
    for c in range(n):
        ox = work[(_OO + 0) * _ROW + c] - cx
        oy = work[(_OO + 1) * _ROW + c] - cy
        oz = work[(_OO + 2) * _ROW + c] - cz
        dx = work[(_OD + 0) * _ROW + c]
        dy = work[(_OD + 1) * _ROW + c]
        dz = work[(_OD + 2) * _ROW + c]
        a = dx * dx + dy * dy + dz * dz
        b = ox * dx + oy * dy + oz * dz
        cc = ox * ox + oy * oy + oz * oz - r * r
        disc = b * b - a * cc
        sq = math.sqrt(disc if disc > 0.0 else 0.0)
        q = -(b + sq) if b > 0.0 else -(b - sq)
        t0 = q / a
        t1 = cc / q
        near = t1 if t0 > t1 else t0
        far = t0 if t0 > t1 else t1
        t_hit = near if near > 0.0 else far
        blocked = disc >= 0.0 and q != 0.0 and t_hit > 0.0 and t_hit < SEGMENT_END
        f = work[_OFLAG * _ROW + c]
        work[_OFLAG * _ROW + c] = _SKIP if blocked and f == _RAY else f


@jit(python=False)
def _pack(work, b0, n, s, t, ns, o32, d32, t32, pending, splat, splat_to):
    """Pack a strategy's shadow rays, path by path, from row ``ns`` (for :func:`resolve`);
    returns the next row.

    Without a branch on the flags, which follow the scene and would be mispredicted: every
    path's ray is written at row ``ns``, which moves on only past a ray (the buffers are
    sized for every strategy, s = 0 included, so the row after the last ray exists). The
    (rows, 3) buffers are written through flat views, indexed without their strides."""
    p_row, p_splat, p_c = pending
    o = o32.reshape(-1)
    d = d32.reshape(-1)
    pc = p_c.reshape(-1)
    cap = t32.shape[0]
    sp = s - 1 if t == 1 else -1
    for c in range(n):
        f = work[_OFLAG * _ROW + c]
        ray = f == _RAY
        work[_BAD * _ROW + c] += 1.0 if f == _INVALID else 0.0
        cr = work[_OC * _ROW + c]
        cg = work[(_OC + 1) * _ROW + c]
        cb = work[(_OC + 2) * _ROW + c]
        if ns < cap:
            e = 3 * ns
            o[e] = work[_OO * _ROW + c]
            o[e + 1] = work[(_OO + 1) * _ROW + c]
            o[e + 2] = work[(_OO + 2) * _ROW + c]
            d[e] = work[_OD * _ROW + c]
            d[e + 1] = work[(_OD + 1) * _ROW + c]
            d[e + 2] = work[(_OD + 2) * _ROW + c]
            t32[ns] = SEGMENT_END
            p_row[ns] = b0 + c
            p_splat[ns] = sp
            pc[e] = cr  # a splat's too, though resolve takes it from the film
            pc[e + 1] = cg
            pc[e + 2] = cb
        if t == 1:
            # a splat waits in the film arrays unless no ray was cast for it
            splat_to[b0 + c, sp] = np.int32(work[_OPIX * _ROW + c]) if ray else -1
            splat[b0 + c, sp, 0] = cr
            splat[b0 + c, sp, 1] = cg
            splat[b0 + c, sp, 2] = cb
        ns += 1 if ray else 0
    return ns


@jit(inline="always")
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
