"""Scattering at surfaces: Lambertian, perfect mirror and smooth dielectric.

Directions are unit vectors pointing *away* from the surface: ``wo`` towards the vertex
the walk came from, ``wi`` towards the next one. ``n`` is the unflipped geometric normal;
every BSDF here is two-sided (a dielectric's index of refraction ``ior`` belongs to the
side opposite ``n``, so a glass ball has outward normals).

Each material has three faces, used everywhere with the same meaning:

``evaluate``
    the BSDF value f_s(wo, wi) (zero for delta materials: a connection never lands on a
    specular direction);
``pdf``
    the solid-angle density with which ``sample`` produces ``wi`` (zero for delta);
``sample``
    a direction ``wi``, its weight f_s |cos θ_i| / p (Veach's ratio in the α recursion,
    1997, Sec. 10.2) and its ``pdf``. For delta materials ``pdf`` is the *delta factor*
    described in :func:`delta_factor`.

Transport direction matters only for refraction: radiance crossing into a medium of index
η_t from η_o is scaled by (η_o/η_t)² (Veach 1997, Sec. 5.2, the non-symmetric BSDF of
refraction); importance is not. ``radiance=True`` for eye subpaths, ``False`` for light
subpaths — as pbrt's TransportMode.

Notes
-----
Delta materials get no density, but multiple importance sampling still needs a number that
is the same function of the path for every technique that can build it. We use the
coefficient of the delta with respect to the measure η² |cos θ| dω, which refraction and
reflection preserve (the étendue, Veach 1997, Sec. 5.2): sampling x_{j+1} through a
specular x_j has "area density" ``c η_{j+1}² |cos θ_{j,j+1}| |cos θ_{j+1}| / d²``
with ``c`` the probability of the discrete choice (reflect or refract). Every technique
that can sample the path carries one such factor per specular vertex, so their ratio is
the exact Jacobian between the techniques' parameterisations; any consistent choice would
keep the estimator unbiased, this one also keeps the balance heuristic exact.

References
----------
.. [1] E. Veach, "Robust Monte Carlo Methods for Light Transport Simulation", PhD thesis,
   Stanford University, 1997.
.. [2] M. Pharr, W. Jakob, G. Humphreys, "Physically Based Rendering", 3rd ed., 2016,
   Sec. 8.2 (Fresnel) and 16.1 (non-symmetric scattering).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from ._vec import dot, madd, normalize, scale, to_world

__all__ = ["DIELECTRIC", "DIFFUSE", "MIRROR", "MATERIAL_TYPES", "evaluate", "fresnel", "pdf",
           "sample"]

DIFFUSE = 0
MIRROR = 1
DIELECTRIC = 2

#: Material type names of the scene format, in the order of their integer codes.
MATERIAL_TYPES = ("diffuse", "mirror", "dielectric")

_INV_PI = 1.0 / math.pi


# Taylor coefficients of sin x / x - 1 and cos x - 1 in x², through x¹⁴ and x¹⁶: on
# |x| <= π/4 the first term left out is below 5e-17 (sin) and 2e-18 (cos)
_SIN = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 8))
_COS = tuple((-1) ** k / math.factorial(2 * k) for k in range(1, 9))
_S1, _S2, _S3, _S4, _S5, _S6, _S7 = _SIN
_C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8 = _COS
_HALF_PI = 0.5 * math.pi


@jit
def cos_sin_2pi(u):
    """cos and sin of 2π u for u in [0, 1), within 2e-16.

    Every diffuse bounce and emission draws an azimuth, so this is worth doing without
    libm: u is reduced exactly to the nearest quarter turn k (4u - k is exact), the
    remainder x = (4u - k) π/2 in [-π/4, π/4] goes through the two polynomials, and k
    picks the signs and the order, with selects rather than branches. That is twice as
    fast as libm's cos with the sine taken from it (7.9 against 16.6 ns), whose sine was
    off by up to 2e-11 where the cosine is near ±1.
    """
    t = 4.0 * u
    k = int(t + 0.5)
    x = (t - k) * _HALF_PI
    z = x * x
    sx = x + x * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * (_S6 + z * _S7))))))
    cx = 1.0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * (_C6 + z * (
        _C7 + z * _C8)))))))
    q = k & 3  # the quarter turn: (cos, sin) of 2πu = (c, s), (-s, c), (-c, -s), (s, -c)
    a = sx if q & 1 else cx
    b = cx if q & 1 else sx
    return (-a if q == 1 or q == 2 else a), (-b if q >= 2 else b)


@jit(inline="always")
def is_delta(mtype):
    """Whether the material scatters only into discrete (specular) directions."""
    return mtype != DIFFUSE


@jit
def fresnel_dielectric(cos_i, eta):
    """Unpolarised Fresnel reflectance for ``cos_i`` >= 0 and relative index
    ``eta`` = η_t / η_i; 1 under total internal reflection."""
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return 1.0
    cos_t = math.sqrt(1.0 - sin2_t)
    rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    return 0.5 * (rs * rs + rp * rp)


@jit(inline="always")
def bsdf_eval(mtype, rgb, n, wo, wi):
    """f_s(wo, wi) as an rgb tuple (zero across the surface and for delta materials)."""
    if mtype == DIFFUSE and dot(n, wo) * dot(n, wi) > 0.0:
        return (rgb[0] * _INV_PI, rgb[1] * _INV_PI, rgb[2] * _INV_PI)
    return (0.0, 0.0, 0.0)


@jit(inline="always")
def bsdf_pdf(mtype, n, wo, wi):
    """Solid-angle density of ``bsdf_sample`` producing ``wi`` (0 for delta materials)."""
    if mtype == DIFFUSE:
        co = dot(n, wo)
        ci = dot(n, wi)
        if co * ci > 0.0:
            return abs(ci) * _INV_PI
    return 0.0


@jit(python=False)
def delta_factor(mtype, ior, n, wo, wi):
    """The delta coefficient of a specular event wo -> wi (see the module Notes).

    The discrete choice probability times η(wi's side)² |cos θ_i|; multiply by
    |cos θ| / d² at the next vertex for its area density. ``wi`` is assumed to be the
    specular partner of ``wo``.
    """
    co = dot(n, wo)
    ci = dot(n, wi)
    if mtype == MIRROR:
        return abs(ci) if co * ci > 0.0 else 0.0
    eta = ior if co > 0.0 else 1.0 / ior
    f = fresnel_dielectric(abs(co), eta)
    if co * ci > 0.0:
        choice = f
    else:
        choice = 1.0 - f
    side = 1.0 if ci > 0.0 else ior
    return choice * side * side * abs(ci)


@jit(python=False)
def bsdf_sample(mtype, rgb, ior, n, wo, u0, u1, radiance):
    """Sample ``wi`` given ``wo``.

    Returns ``(wi, weight, pdf, delta, ok)``: ``weight`` = f_s |cos θ_i| / pdf as rgb,
    ``pdf`` the solid-angle density (non-delta) or the delta factor (delta), ``ok`` False
    when no direction can be produced (``wo`` in the tangent plane, or a zero weight).
    """
    co = dot(n, wo)
    if co == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False, False
    sgn = 1.0 if co > 0.0 else -1.0
    nf = scale(n, sgn)  # the normal on wo's side
    cos_o = abs(co)
    if mtype == DIFFUSE:
        r = math.sqrt(u0)
        c, s = cos_sin_2pi(u1)
        z = math.sqrt(max(0.0, 1.0 - u0))
        wi = to_world((r * c, r * s, z), nf)
        p = z * _INV_PI
        ok = p > 0.0
        return wi, (rgb[0], rgb[1], rgb[2]), p, False, ok
    reflect = madd(scale(wo, -1.0), nf, 2.0 * cos_o)
    if mtype == MIRROR:
        wi = normalize(reflect)
        return wi, (rgb[0], rgb[1], rgb[2]), cos_o, True, True
    # smooth dielectric: reflect with probability F, refract otherwise (Snell's law)
    eta = ior if co > 0.0 else 1.0 / ior  # η_t / η_o
    f = fresnel_dielectric(cos_o, eta)
    if u0 < f:
        wi = normalize(reflect)
        side = 1.0 if dot(n, wi) > 0.0 else ior
        return wi, (1.0, 1.0, 1.0), f * side * side * cos_o, True, True
    sin2_t = (1.0 - cos_o * cos_o) / (eta * eta)
    cos_t = math.sqrt(max(0.0, 1.0 - sin2_t))
    wi = normalize(madd(scale(wo, -1.0 / eta), nf, cos_o / eta - cos_t))
    w = 1.0 / (eta * eta) if radiance else 1.0
    side = 1.0 if dot(n, wi) > 0.0 else ior
    return wi, (w, w, w), (1.0 - f) * side * side * cos_t, True, True


# ---- vectorised wrappers (tests and users; the renderer calls the kernels directly) -----

@jit
def _sample_many(mtype, rgb, ior, n, wo, u, radiance, wi_out, w_out, p_out, d_out, ok_out):
    for i in range(n.shape[0]):
        wi, w, p, d, ok = bsdf_sample(mtype, (rgb[0], rgb[1], rgb[2]), ior,
                                      (n[i, 0], n[i, 1], n[i, 2]),
                                      (wo[i, 0], wo[i, 1], wo[i, 2]), u[i, 0], u[i, 1], radiance)
        for k in range(3):
            wi_out[i, k] = wi[k]
            w_out[i, k] = w[k]
        p_out[i] = p
        d_out[i] = d
        ok_out[i] = ok


@jit
def _eval_many(mtype, rgb, n, wo, wi, f_out, p_out):
    for i in range(n.shape[0]):
        nn = (n[i, 0], n[i, 1], n[i, 2])
        a = (wo[i, 0], wo[i, 1], wo[i, 2])
        b = (wi[i, 0], wi[i, 1], wi[i, 2])
        f = bsdf_eval(mtype, (rgb[0], rgb[1], rgb[2]), nn, a, b)
        for k in range(3):
            f_out[i, k] = f[k]
        p_out[i] = bsdf_pdf(mtype, nn, a, b)


def _material(kind, color):
    if kind not in MATERIAL_TYPES:
        shown = ", ".join(repr(m) for m in MATERIAL_TYPES)
        raise ValueError(f"{kind!r} is not a valid material type. It must be one of {{{shown}}}")
    rgb = np.broadcast_to(np.asarray(color, dtype=np.float64), (3,)).copy()
    return np.int64(MATERIAL_TYPES.index(kind)), rgb


def _dirs(x, name):
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=np.float64)))
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3); got {np.shape(x)}")
    return a


def sample(kind, normal, wo, u, *, color=1.0, ior=1.5, radiance=True):
    """Sample scattered directions for ``N`` configurations at once.

    Parameters
    ----------
    kind : {"diffuse", "mirror", "dielectric"}
    normal, wo : array_like, shape (N, 3)
        Unit geometric normals and unit outgoing directions (towards the previous vertex).
    u : array_like, shape (N, 2)
        Uniform numbers in [0, 1).
    color : float or rgb
        Diffuse albedo or mirror reflectance.
    ior : float
        Index of refraction of a dielectric (of the side opposite the normal).
    radiance : bool
        Transport radiance (eye subpaths) rather than importance (light subpaths).

    Returns
    -------
    dict
        ``wi`` (N, 3), ``weight`` (N, 3) = f |cos| / pdf, ``pdf`` (N,) (the delta factor for
        mirror and dielectric), ``delta`` (N,) bool, ``ok`` (N,) bool.

    Examples
    --------
    >>> import numpy as np
    >>> s = sample("mirror", [[0, 0, 1]], [[0.6, 0, 0.8]], [[0.5, 0.5]])
    >>> s["wi"].round(12).tolist(), s["delta"].tolist()
    ([[-0.6, 0.0, 0.8]], [True])
    """
    mtype, rgb = _material(kind, color)
    n, o = _dirs(normal, "normal"), _dirs(wo, "wo")
    uu = np.ascontiguousarray(np.atleast_2d(np.asarray(u, dtype=np.float64)))
    if n.shape != o.shape or uu.shape != (n.shape[0], 2):
        raise ValueError(f"normal, wo must be (N, 3) and u (N, 2); got {n.shape}, {o.shape}, "
                         f"{uu.shape}")
    N = n.shape[0]
    out = dict(wi=np.empty((N, 3)), weight=np.empty((N, 3)), pdf=np.empty(N),
               delta=np.empty(N, np.bool_), ok=np.empty(N, np.bool_))
    _sample_many(mtype, rgb, float(ior), n, o, uu, bool(radiance), out["wi"], out["weight"],
                 out["pdf"], out["delta"], out["ok"])
    return out


def evaluate(kind, normal, wo, wi, *, color=1.0):
    """The BSDF value f_s(wo, wi) as (N, 3) rgb (zero for delta materials).

    Examples
    --------
    >>> import numpy as np
    >>> f = evaluate("diffuse", [[0, 0, 1]], [[0, 0, 1]], [[0, 0.6, 0.8]], color=0.5)
    >>> bool(np.allclose(f, 0.5 / np.pi))
    True
    """
    mtype, rgb = _material(kind, color)
    n, a, b = _dirs(normal, "normal"), _dirs(wo, "wo"), _dirs(wi, "wi")
    f = np.empty((n.shape[0], 3))
    p = np.empty(n.shape[0])
    _eval_many(mtype, rgb, n, a, b, f, p)
    return f


def pdf(kind, normal, wo, wi):
    """The solid-angle density with which :func:`sample` produces ``wi`` (0 for delta).

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.isclose(pdf("diffuse", [[0, 0, 1]], [[0, 0, 1]], [[0, 0, 1]])[0], 1 / np.pi))
    True
    """
    mtype, rgb = _material(kind, 1.0)
    n, a, b = _dirs(normal, "normal"), _dirs(wo, "wo"), _dirs(wi, "wi")
    f = np.empty((n.shape[0], 3))
    p = np.empty(n.shape[0])
    _eval_many(mtype, rgb, n, a, b, f, p)
    return p


def fresnel(cos_i, eta):
    """Unpolarised Fresnel reflectance of a smooth dielectric boundary.

    Parameters
    ----------
    cos_i : float
        Cosine of the angle of incidence, in [0, 1].
    eta : float
        Relative index of refraction η_t / η_i.

    Examples
    --------
    >>> round(fresnel(1.0, 1.5), 6)   # ((1.5 - 1) / (1.5 + 1))**2
    0.04
    >>> fresnel(0.1, 1 / 1.5)          # beyond the critical angle
    1.0
    """
    return float(fresnel_dielectric(float(cos_i), float(eta)))
