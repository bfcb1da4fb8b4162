"""Diffuse area lights on triangles and spheres: sampling by area, densities, emission.

Every emissive primitive (a triangle of an emissive mesh, or an emissive sphere) is one
light. A light is chosen with probability proportional to its power (area times mean
radiance), then a point on it uniformly by area, so the area density of a light point is
``pmf / area`` (Veach's P_A(y0)). Emission is diffuse and one-sided (on the side the
normal points to): L_e = L_e⁽⁰⁾ L_e⁽¹⁾ with L_e⁽⁰⁾ = π L_e the exitance and L_e⁽¹⁾ = 1/π on
the front hemisphere, sampled cosine-weighted (p(ω) = cos θ / π, so L_e⁽¹⁾ cos θ / p = 1).

One dimension chooses the light and, rescaled to [0, 1) within the chosen light's share,
is reused as the first coordinate of the point on it; the paper's layout gives the first
vertex of a light subpath exactly two dimensions.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from ._vec import dot, madd, scale, to_world
from .bsdf import cos_sin_2pi

__all__ = ["build_lights", "sample_points"]

_INV_PI = 1.0 / math.pi
_ONE_MINUS = 1.0 - 2.0**-53


def build_lights(n_tri, tri_area, tri_emission, sph_r, sph_emission):
    """Light tables from per-primitive emission.

    Returns ``(prim_light, light_prim, light_cdf, light_pmf, light_area, light_le)``:
    ``prim_light[p]`` is the light index of primitive ``p`` (triangles first, then
    spheres) or -1.
    """
    areas = np.concatenate([tri_area, 4.0 * np.pi * np.asarray(sph_r) ** 2])
    emission = np.concatenate([tri_emission.reshape(-1, 3), sph_emission.reshape(-1, 3)])
    power = areas * (emission / 3.0).sum(axis=1)  # the mean, without overflow
    lit = np.flatnonzero(power > 0.0)
    if lit.size:
        power = power / power[lit].max()  # huge emissions must not overflow the sum
    prim_light = np.full(areas.size, -1, dtype=np.int32)
    prim_light[lit] = np.arange(lit.size, dtype=np.int32)
    pmf = power[lit] / power[lit].sum() if lit.size else np.zeros(0)
    cdf = np.cumsum(pmf)
    if cdf.size:
        cdf[-1] = 1.0
    return (prim_light, lit.astype(np.int32), cdf, pmf, areas[lit].copy(),
            np.ascontiguousarray(emission[lit]))


@jit(inline="always")
def triangle_point(p0, e1, e2, u0, u1):
    """A uniform point of the triangle p0 + a e1 + b e2 (a, b >= 0, a + b <= 1)."""
    s = math.sqrt(u0)
    return madd(madd(p0, e1, s * (1.0 - u1)), e2, s * u1)


@jit(python=False)
def sphere_surface_point(c, r, sign, u0, u1):
    """A uniform point of the sphere and its normal (outward times ``sign``)."""
    z = 1.0 - 2.0 * u0
    rr = math.sqrt(max(0.0, 1.0 - z * z))
    cos_phi, sin_phi = cos_sin_2pi(u1)
    d = (rr * cos_phi, rr * sin_phi, z)
    return madd(c, d, r), scale(d, sign)


@jit(python=False)
def light_slot(cdf, u):
    """Index ``i`` with cdf[i-1] <= u < cdf[i] and ``u`` rescaled to [0, 1) within it
    (called once per path; one array argument)."""
    lo, hi = 0, cdf.shape[0] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if u < cdf[mid]:
            hi = mid
        else:
            lo = mid + 1
    start = cdf[lo - 1] if lo > 0 else 0.0
    width = cdf[lo] - start
    v = (u - start) / width if width > 0.0 else 0.0
    return lo, min(max(v, 0.0), _ONE_MINUS)


@jit(python=False)
def emission_sample(n, u0, u1):
    """A cosine-weighted direction on the front of ``n`` and its solid-angle density."""
    r = math.sqrt(u0)
    c, s = cos_sin_2pi(u1)
    z = math.sqrt(max(0.0, 1.0 - u0))
    return to_world((r * c, r * s, z), n), z * _INV_PI


@jit(inline="always")
def emission_pdf(n, w):
    """Solid-angle density of :func:`emission_sample` (L_e⁽¹⁾ is this over cos θ)."""
    c = dot(n, w)
    return c * _INV_PI if c > 0.0 else 0.0


@jit
def _sample_many(G, u, pos, nrm, prim, pdf):
    cdf, lprim, pmf, area = G.light_cdf, G.light_prim, G.light_pmf, G.light_area
    p0, e1, e2, tn = G.tri_p0, G.tri_e1, G.tri_e2, G.tri_n
    sc, sr, ss = G.sph_c, G.sph_r, G.sph_sign
    for i in range(u.shape[0]):
        li, v = light_slot(cdf, u[i, 0])
        q = lprim[li]
        if q < G.n_tri:
            p = triangle_point((p0[q, 0], p0[q, 1], p0[q, 2]), (e1[q, 0], e1[q, 1], e1[q, 2]),
                               (e2[q, 0], e2[q, 1], e2[q, 2]), v, u[i, 1])
            n = (tn[q, 0], tn[q, 1], tn[q, 2])
        else:
            k = q - G.n_tri
            p, n = sphere_surface_point((sc[k, 0], sc[k, 1], sc[k, 2]), sr[k], ss[k], v, u[i, 1])
        for a in range(3):
            pos[i, a] = p[a]
            nrm[i, a] = n[a]
        prim[i] = q
        pdf[i] = pmf[li] / area[li]


def sample_points(geometry, u):
    """Light points for uniform ``u`` (N, 2) exactly as light subpaths start:
    ``(position, normal, prim, pdf_area)``."""
    u = np.ascontiguousarray(u, dtype=np.float64)
    n = u.shape[0]
    out = (np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64), np.empty(n))
    _sample_many(geometry.arrays, u, *out)
    return out
