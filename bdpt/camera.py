"""The pinhole camera: primary rays, its importance W_e, and the pdfs of t = 1 splatting.

The film is the rectangle at distance 1 in front of the pinhole spanning
[-tan_w, tan_w] x [-tan_h, tan_h] (tan_h = tan(fov / 2), tan_w = tan_h W / H), of area
A = 4 tan_w tan_h. Pixel (px, py) covers raster [px, px + 1) x [py, py + 1), row 0 at the
top. An eye subpath picks a film point uniformly inside its pixel.

Notes
-----
The importance of the whole film, normalised so that ∫ W_e(ω) cos θ dω = 1, is

    W_e(ω) = 1 / (A cos⁴ θ)

(θ between ω and the optical axis; pbrt's ``PerspectiveCamera::We``), and a film point
drawn with density 1/A gives the direction density p(ω) = 1 / (A cos³ θ). Multiple
importance sampling compares every technique with these whole-film densities: each
(pixel, sample) slot draws one eye subpath and one light subpath, so eye and light
techniques have the same sample count W H spp over the film. An eye sample of pixel j
then contributes its radiance estimate to pixel j, and a t = 1 connection contributes
f G W_e to whichever pixel it lands on; both are divided by spp, and the expected
splatted sum of pixel j is its mean radiance (Veach 1997, Sec. 10.3.4, and pbrt-v3's
``BDPTIntegrator``). In Veach's factorisation W_e = W_e⁽⁰⁾ W_e⁽¹⁾ with W_e⁽⁰⁾ a delta at the
pinhole, so α^E_1 = 1 and α^E_2 = W_e⁽¹⁾ cos θ / p(ω) = 1.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from ._vec import dot, scale, sub

__all__ = ["Camera"]

# layout of the camera array handed to kernels
_POS, _FWD, _RIGHT, _UP = 0, 3, 6, 9
_W, _H, _AREA, _TANW, _TANH = 12, 13, 14, 15, 16
_SX, _SY = 17, 18  # raster units per unit of film: W / (2 tan_w), H / (2 tan_h)
_SIZE = 19


class Camera:
    """A pinhole camera (see the module docstring for its conventions).

    Parameters
    ----------
    position, look_at, up : array_like (3,)
    fov : float
        Vertical field of view in degrees.
    width, height : int
        Image size in pixels.

    Examples
    --------
    >>> cam = Camera((0, 0, 0), (0, 0, -1), fov=90, width=4, height=2)
    >>> cam.film_area       # (2 tan 45° W/H) * (2 tan 45°)
    8.0
    >>> cam.pixel_of([[1.0, 0.49, -1.0]]).tolist()   # upper right of the film
    [3]
    """

    def __init__(self, position, look_at, *, up=(0.0, 1.0, 0.0), fov=40.0, width=64,
                 height=64) -> None:
        pos = np.asarray(position, dtype=np.float64)
        fwd = np.asarray(look_at, dtype=np.float64) - pos
        fwd = fwd / np.linalg.norm(fwd)
        right = np.cross(fwd, np.asarray(up, dtype=np.float64))
        right = right / np.linalg.norm(right)
        true_up = np.cross(right, fwd)
        self.width, self.height = int(width), int(height)
        tan_h = math.tan(math.radians(float(fov)) / 2.0)
        tan_w = tan_h * self.width / self.height
        arr = np.zeros(_SIZE)
        arr[_POS:_POS + 3] = pos
        arr[_FWD:_FWD + 3] = fwd
        arr[_RIGHT:_RIGHT + 3] = right
        arr[_UP:_UP + 3] = true_up
        arr[_W], arr[_H] = self.width, self.height
        arr[_AREA] = 4.0 * tan_w * tan_h
        arr[_TANW], arr[_TANH] = tan_w, tan_h
        arr[_SX], arr[_SY] = 0.5 * self.width / tan_w, 0.5 * self.height / tan_h
        self.array = arr
        self.position = pos

    @classmethod
    def from_dict(cls, cam: dict, *, width=None, height=None) -> Camera:
        """The camera of a scene document, optionally at another resolution."""
        return cls(cam["position"], cam["look_at"], up=cam["up"], fov=cam["fov"],
                   width=cam["width"] if width is None else width,
                   height=cam["height"] if height is None else height)

    @property
    def film_area(self) -> float:
        return float(self.array[_AREA])

    def rays(self, pixel, u):
        """Unit directions of primary rays through raster points ``pixel`` + ``u``."""
        pixel = np.ascontiguousarray(pixel, dtype=np.int64)
        u = np.ascontiguousarray(u, dtype=np.float64)
        out = np.empty((pixel.size, 3))
        _rays(self.array, pixel, u, out)
        return out

    def pixel_of(self, points):
        """The pixel each point projects to, -1 when outside the film or behind."""
        pts = np.ascontiguousarray(np.atleast_2d(points), dtype=np.float64)
        out = np.empty(pts.shape[0], dtype=np.int64)
        _project_many(self.array, pts, out)
        return out

    def importance(self, directions):
        """W_e(ω) = 1 / (A cos⁴ θ) for unit ``directions`` (0 outside the film)."""
        d = np.ascontiguousarray(np.atleast_2d(directions), dtype=np.float64)
        out = np.empty(d.shape[0])
        _importance_many(self.array, d, out)
        return out


@jit(inline="always")
def camera_tuple(cam):
    """The camera array as a tuple, for kernels to pass to the helpers below without
    reference counting inside their loops."""
    return (cam[0], cam[1], cam[2], cam[3], cam[4], cam[5], cam[6], cam[7], cam[8], cam[9],
            cam[10], cam[11], cam[12], cam[13], cam[14], cam[15], cam[16], cam[17], cam[18])


@jit(python=False)
def camera_ray(cam, px, py, u0, u1):
    """Direction through raster point (px + u0, py + u1) and cos θ to the optical axis."""
    x = (2.0 * (px + u0) / cam[_W] - 1.0) * cam[_TANW]
    y = (1.0 - 2.0 * (py + u1) / cam[_H]) * cam[_TANH]
    d = (cam[_FWD] + x * cam[_RIGHT] + y * cam[_UP],
         cam[_FWD + 1] + x * cam[_RIGHT + 1] + y * cam[_UP + 1],
         cam[_FWD + 2] + x * cam[_RIGHT + 2] + y * cam[_UP + 2])
    inv = 1.0 / math.sqrt(1.0 + x * x + y * y)
    return (d[0] * inv, d[1] * inv, d[2] * inv), inv


@jit(inline="always")
def camera_position(cam):
    return (cam[_POS], cam[_POS + 1], cam[_POS + 2])


@jit(inline="always")
def camera_pdf_dir(cam, cos_theta):
    """Solid-angle density 1 / (A cos³ θ) of a primary ray over the whole film."""
    return 1.0 / (cam[_AREA] * cos_theta * cos_theta * cos_theta)


@jit(inline="always")
def camera_importance(cam, cos_theta):
    """W_e = 1 / (A cos⁴ θ): importance of the whole film (Veach's W_e⁽¹⁾)."""
    c2 = cos_theta * cos_theta
    return 1.0 / (cam[_AREA] * c2 * c2)


@jit(python=False)
def camera_project(cam, p):
    """Project world point ``p`` to the film.

    Returns ``(pixel, w, dist, cos θ)``: the pixel index (row-major, -1 when ``p`` is
    outside the film or behind the camera), the unit direction from the pinhole to ``p``,
    the distance and cos θ (0 behind the camera). Without branches, so that the loop of
    light-tracing connections over a block of paths that calls it is vectorised
    (:mod:`bdpt.connect`).
    """
    v = sub(p, camera_position(cam))
    dist = math.sqrt(dot(v, v))
    w = scale(v, 1.0 / dist)
    c = w[0] * cam[_FWD] + w[1] * cam[_FWD + 1] + w[2] * cam[_FWD + 2]
    # the film point (w . right, w . up) / c in units of tan, scaled to raster units: one
    # division for both coordinates
    ic = 1.0 / c
    fx = 0.5 * cam[_W] + (w[0] * cam[_RIGHT] + w[1] * cam[_RIGHT + 1]
                          + w[2] * cam[_RIGHT + 2]) * ic * cam[_SX]
    fy = 0.5 * cam[_H] - (w[0] * cam[_UP] + w[1] * cam[_UP + 1]
                          + w[2] * cam[_UP + 2]) * ic * cam[_SY]
    seen = c > 0.0 and fx >= 0.0 and fx < cam[_W] and fy >= 0.0 and fy < cam[_H]
    ix = min(int(fx) if seen else 0, int(cam[_W]) - 1)  # fx may be NaN where not seen
    iy = min(int(fy) if seen else 0, int(cam[_H]) - 1)
    return (iy * int(cam[_W]) + ix if seen else -1), w, dist, (c if c > 0.0 else 0.0)


@jit
def _rays(cam_array, pixel, u, out):
    cam = camera_tuple(cam_array)
    w = int(cam[_W])
    for i in range(pixel.shape[0]):
        d, _ = camera_ray(cam, pixel[i] % w, pixel[i] // w, u[i, 0], u[i, 1])
        out[i, 0], out[i, 1], out[i, 2] = d


@jit
def _project_many(cam_array, pts, out):
    cam = camera_tuple(cam_array)
    for i in range(pts.shape[0]):
        pix, _, _, _ = camera_project(cam, (pts[i, 0], pts[i, 1], pts[i, 2]))
        out[i] = pix


@jit
def _importance_many(cam_array, d, out):
    cam = camera_tuple(cam_array)
    for i in range(d.shape[0]):
        p = (cam[_POS] + d[i, 0], cam[_POS + 1] + d[i, 1], cam[_POS + 2] + d[i, 2])
        pix, _, _, c = camera_project(cam, p)
        out[i] = camera_importance(cam, c) if pix >= 0 else 0.0
