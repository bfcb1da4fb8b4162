"""Ray queries: triangles through Embree, analytic spheres through Numba.

:class:`Geometry` compiles a :class:`~bdpt.scene.Scene` into flat arrays (a
:data:`SceneArrays` named tuple the kernels read) and one Embree scene holding every
triangle (:mod:`bdpt.embree`: the Embree embreex ships, queried as embreex's ``run()``
queries it). Closest-hit and occlusion queries run in large batches, one ray at a time
without the GIL, so threads tracing chunks of a batch use as many cores. Spheres are
intersected exactly in float64, so a glass ball and a lamp bulb are true spheres.

Embree has no ray ``tnear`` here, so every ray leaving a surface starts from a point moved
``eps`` along the normal to the side it leaves towards (:func:`offset_origin`);
``eps`` is 1e-5 of the scene's size, hundreds of float32 ulps, so a ray can never hit the
plane it leaves. Hit points on triangles are recomputed in float64 from Embree's
barycentrics, so they lie on the triangle whatever float32 did to the ray.

Primitive ids: triangles ``0 .. n_tri - 1`` in scene order, then spheres.
"""

from __future__ import annotations

import itertools
import math
import os
import threading
from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import embree
from ._jit import jit
from ._vec import dot, madd, normalize, scale, sub
from .bsdf import DIELECTRIC, MATERIAL_TYPES
from .lights import build_lights
from .scene import Scene, SceneError

__all__ = ["Geometry", "SceneArrays", "default_threads"]

#: Everything the kernels need to know about a scene.
SceneArrays = namedtuple("SceneArrays", [
    "n_tri", "eps",
    "tri_p0", "tri_e1", "tri_e2", "tri_n", "tri_mat",
    "sph_c", "sph_r", "sph_sign", "sph_mat",
    "mat_type", "mat_rgb", "mat_ior",
    "prim_light", "light_prim", "light_cdf", "light_pmf", "light_area", "light_le",
])

_NO_HIT = np.inf
#: The ray length embreex starts a closest-hit query with when given no distances.
EMBREEX_TFAR = np.float32(1e37)
#: Where a shadow ray stops: its direction is the whole segment between two (offset)
#: points, so t counts in segments, and it stops a relative 1e-6 short of the far end.
#: No normalisation is needed, as Embree takes directions of any length.
SEGMENT_END = 1.0 - 1e-6


def default_threads() -> int:
    """Threads a render uses by default: the cores this process may run on, at most 8."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(8, n))


_POOLS: dict[int, ThreadPoolExecutor] = {}
_POOL_LOCK = threading.Lock()


def _split_chunk(n: int, threads: int) -> int:
    """A chunk that splits ``n`` rays evenly over ``threads``, in parts of at least 1024
    (fewer rays are not worth a thread)."""
    return max(1024, -(-n // threads))


def _pool(workers: int) -> ThreadPoolExecutor:
    with _POOL_LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            pool = _POOLS[workers] = ThreadPoolExecutor(workers, thread_name_prefix="bdpt")
    return pool


def chunk_workers(n: int, threads: int, chunk: int) -> int:
    """Threads :func:`run_chunks` uses for ``n`` items in chunks of ``chunk``: up to
    ``threads``, and no more than there are chunks (at least one)."""
    return max(1, min(threads, -(-n // chunk)))


def chunk_bounds(n: int, chunk: int, workers: int) -> list[int]:
    """Where :func:`run_chunks` cuts ``range(n)``: chunks of ``chunk`` items, but on
    several workers the last ``workers`` chunks' worth in quarter chunks, so the worker
    done first waits for at most a quarter chunk of another's."""
    if workers == 1:
        return [min(n, c * chunk) for c in range(-(-n // chunk) + 1)]
    head = max(0, n - workers * chunk) // chunk * chunk
    quarter = -(-chunk // 4)
    return list(range(0, head, chunk)) + list(range(head, n, quarter)) + [n]


def run_chunks(fn, n: int, threads: int, chunk: int, first=None):
    """Call ``fn(lo, hi)`` on consecutive chunks of ``range(n)`` (:func:`chunk_bounds`:
    ``chunk`` items each, smaller at the end), on up to ``threads`` threads that each
    take the next chunk as soon as they are done with one; results in chunk order. The
    calling thread is one of them, and calls ``first()`` (if given) before it takes a
    chunk.

    Paths differ widely in cost (a pixel that sees the glass ball against one that sees a
    wall), so equal halves of a batch keep one thread waiting for the other; several
    chunks per thread, taken in turn, even that out, and smaller ones at the end leave
    less to wait for. ``fn`` must release the GIL for its
    work (Numba ``nogil`` kernels do). Should the calling thread be interrupted
    (Ctrl-C), no further chunk starts and the other threads' chunks finish before the
    exception goes on.
    """
    workers = chunk_workers(n, threads, chunk)
    bounds = chunk_bounds(n, chunk, workers)
    k = len(bounds) - 1
    if workers == 1:
        if first is not None:
            first()
        return [fn(bounds[c], bounds[c + 1]) for c in range(k)]
    out = [None] * k
    ticket = itertools.count()  # next() on a count is atomic under the GIL
    stop = []

    def work():
        while not stop and (c := next(ticket)) < k:
            out[c] = fn(bounds[c], bounds[c + 1])

    futures = [_pool(workers - 1).submit(work) for _ in range(workers - 1)]
    try:
        if first is not None:
            first()
        work()
    except BaseException:
        stop.append(True)
        raise
    finally:
        for f in futures:
            f.exception()  # wait; an error of the calling thread's own goes first
    for f in futures:
        f.result()
    return out


class Geometry:
    """A scene compiled for ray queries (see the module docstring).

    Parameters
    ----------
    scene : Scene
    threads : int, optional
        Threads for batched queries (default :func:`default_threads`).

    Examples
    --------
    >>> import bdpt
    >>> geo = Geometry(bdpt.scenes.get("furnace"))
    >>> hit = geo.intersect([[0.0, 0.0, 0.0]], [[0.0, 0.0, -1.0]])
    >>> hit["t"].round(6).tolist(), hit["position"].round(6).tolist()
    ([1.0], [[0.0, 0.0, -1.0]])
    """

    def __init__(self, scene: Scene, *, threads: int | None = None) -> None:
        scene.validate()
        self.source = scene.source
        self.threads = default_threads() if threads is None else int(threads)
        mats = scene.materials
        names = list(mats)
        mat_type = np.array([MATERIAL_TYPES.index(mats[k]["type"]) for k in names], np.int32)
        mat_rgb = np.array([mats[k].get("albedo", mats[k].get("reflectance", [1.0] * 3))
                            for k in names], np.float64).reshape(-1, 3)
        mat_ior = np.array([mats[k].get("ior", 1.0) for k in names], np.float64)

        verts, faces, tri_mat, tri_emit, tri_shape = [], [], [], [], []
        sph_c, sph_r, sph_sign, sph_mat, sph_emit, sph_shape = [], [], [], [], [], []
        nv = 0
        self.watertight = {}
        for i, e in enumerate(scene._shape_entries()):
            emission = e.get("emission", [0.0, 0.0, 0.0])
            m = names.index(e["material"])
            if e["type"] == "sphere":
                sph_c.append(e["center"])
                sph_r.append(e["radius"])
                sph_sign.append(-1.0 if e["inward"] else 1.0)
                sph_mat.append(m)
                sph_emit.append(emission)
                sph_shape.append(i)
                continue
            v, f = scene.mesh_arrays(i)
            verts.append(v)
            faces.append(f + nv)
            nv += v.shape[0]
            tri_mat.append(np.full(f.shape[0], m, np.int32))
            tri_emit.append(np.tile(np.asarray(emission, np.float64), (f.shape[0], 1)))
            tri_shape.append(np.full(f.shape[0], i, np.int64))
            self.watertight[i] = (v, f)

        V = np.concatenate(verts) if verts else np.zeros((0, 3))
        F = np.concatenate(faces).astype(np.int64) if faces else np.zeros((0, 3), np.int64)
        p0, p1, p2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
        e1, e2 = p1 - p0, p2 - p0
        cr = np.cross(e1, e2)
        area2 = np.linalg.norm(cr, axis=1)
        keep = area2 > 0.0  # degenerate triangles can neither be hit nor sampled
        n = np.zeros_like(cr)
        n[keep] = cr[keep] / area2[keep, None]
        tri_area = np.where(keep, 0.5 * area2, 0.0)
        tri_mat = np.concatenate(tri_mat) if tri_mat else np.zeros(0, np.int32)
        tri_emit = np.concatenate(tri_emit) if tri_emit else np.zeros((0, 3))
        tri_emit = np.where(keep[:, None], tri_emit, 0.0)
        self.prim_shape = np.concatenate(
            (np.concatenate(tri_shape) if tri_shape else np.zeros(0, np.int64),
             np.asarray(sph_shape, np.int64)))

        sph_c = np.asarray(sph_c, np.float64).reshape(-1, 3)
        sph_r = np.asarray(sph_r, np.float64)
        lo = [V.min(axis=0)] if V.size else []
        hi = [V.max(axis=0)] if V.size else []
        if sph_r.size:
            lo.append((sph_c - sph_r[:, None]).min(axis=0))
            hi.append((sph_c + sph_r[:, None]).max(axis=0))
        self.bbox = (np.min(lo, axis=0), np.max(hi, axis=0))
        size = max(float(np.abs(np.concatenate(self.bbox)).max()),
                   float(np.linalg.norm(self.bbox[1] - self.bbox[0])))
        self.eps = 1e-5 * max(size, 1e-30)

        lights = build_lights(F.shape[0], tri_area, tri_emit, sph_r,
                              np.asarray(sph_emit, np.float64).reshape(-1, 3))
        if lights[1].size == 0:
            raise SceneError(f"{self.source}: shapes: the scene has no light: give at least "
                             f"one shape a positive 'emission'")
        self.arrays = SceneArrays(
            np.int64(F.shape[0]), float(self.eps),
            np.ascontiguousarray(p0), np.ascontiguousarray(e1), np.ascontiguousarray(e2),
            np.ascontiguousarray(n), tri_mat.astype(np.int32),
            sph_c, sph_r, np.asarray(sph_sign, np.float64), np.asarray(sph_mat, np.int32),
            mat_type, np.ascontiguousarray(mat_rgb), mat_ior, *lights)
        self.n_triangles = int(F.shape[0])
        self.n_spheres = int(sph_r.size)
        self.n_lights = int(lights[1].size)

        # the triangles as Embree takes them, and their scene (none without triangles)
        self._triangles = (V.astype(np.float32), F.astype(np.uint32))
        self._scene = embree.TriangleScene(*self._triangles) if F.shape[0] else None
        #: The Embree scene's handle for the kernels' queries (:mod:`bdpt.embree`); 0 for
        #: none.
        self.embree_handle = self._scene.handle if self._scene is not None else 0
        self._embreex = None

    def embreex_scene(self):
        """embreex's own scene of the same triangles (its ``run()`` is the reference the
        kernels' queries are checked and timed against), built on first use; None
        without triangles."""
        if self._embreex is None and self.n_triangles:
            from embreex import mesh_construction, rtcore_scene

            emb = rtcore_scene.EmbreeScene(robust=True)
            V, F = self._triangles
            mesh = mesh_construction.TriangleMesh(emb, V, F.astype(np.int32))
            # commit now, single-threaded: run() commits lazily, which must not race
            emb.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
            self._embreex = (emb, mesh)
        return None if self._embreex is None else self._embreex[0]

    # ---- batched Embree queries (float32 in, as Embree wants) ---------------------------
    def trace_hits(self, o32, d32, tfar32):
        """Closest triangle hits of rays traced on the calling thread (what the renderer's
        kernels do in place, :func:`bdpt.embree.intersect`; thread-safe).

        ``tfar32`` must hold :data:`EMBREEX_TFAR`, embreex's own start value, so the
        answers are those of embreex's ``run()`` without distances; the hit distances
        are written into it in place. Returns ``(tfar32, prim, u, v)``: prim -1 for a
        miss, whose tfar stays the start value.
        """
        n = o32.shape[0]
        prim = np.empty(n, np.int32)
        u = np.zeros(n, np.float32)
        v = np.zeros(n, np.float32)
        embree.intersect(self.embree_handle, o32, d32, tfar32, prim, u, v, n,
                         embree.ray_buffer())
        return tfar32, prim, u, v

    def trace_occluded(self, o32, d32, tfar32):
        """Occlusion of rays traced on the calling thread: int32, >= 0 where a triangle
        blocks the ray before ``tfar32`` (:func:`bdpt.embree.occluded`)."""
        n = o32.shape[0]
        blocked = np.empty(n, np.int32)
        embree.occluded(self.embree_handle, o32, d32, tfar32, blocked, n,
                        embree.ray_buffer())
        return blocked

    def embree_intersect(self, o32, d32):
        """Closest triangle hits: ``(tfar, prim, u, v)``; prim -1 and tfar inf for misses."""
        n = o32.shape[0]
        tfar = np.full(n, EMBREEX_TFAR, np.float32)
        prim = np.full(n, -1, np.int32)
        u = np.zeros(n, np.float32)
        v = np.zeros(n, np.float32)

        def part(lo, hi):
            _, prim[lo:hi], u[lo:hi], v[lo:hi] = self.trace_hits(o32[lo:hi], d32[lo:hi],
                                                                 tfar[lo:hi])

        run_chunks(part, n, self.threads, _split_chunk(n, self.threads))
        tfar[prim < 0] = _NO_HIT
        return tfar, prim, u, v

    def embree_occluded(self, o32, d32, tfar32):
        """Whether a triangle blocks each ray before ``tfar32``."""
        n = o32.shape[0]
        blocked = np.zeros(n, np.bool_)

        def part(lo, hi):
            blocked[lo:hi] = self.trace_occluded(o32[lo:hi], d32[lo:hi], tfar32[lo:hi]) >= 0

        run_chunks(part, n, self.threads, _split_chunk(n, self.threads))
        return blocked

    # ---- float64 queries for tests and checks -------------------------------------------
    def intersect(self, origins, directions):
        """Closest hits of rays (triangles and spheres).

        Returns
        -------
        dict
            ``t`` (inf for a miss), ``prim`` (-1 for a miss), ``position``, ``normal``
            (the unflipped geometric normal).
        """
        o = np.ascontiguousarray(np.atleast_2d(origins), dtype=np.float64)
        d = np.ascontiguousarray(np.atleast_2d(directions), dtype=np.float64)
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        tfar, prim, u, v = self.embree_intersect(o.astype(np.float32), d.astype(np.float32))
        out_t = np.empty(o.shape[0])
        out_p = np.empty(o.shape[0], np.int64)
        pos = np.empty_like(o)
        nrm = np.empty_like(o)
        G = self.arrays
        _finish_hits(G.sph_c, G.sph_r, G.sph_sign, G.tri_p0, G.tri_e1, G.tri_e2, G.tri_n,
                     G.n_tri, o, d, tfar, prim, u, v, out_t, out_p, pos, nrm)
        return {"t": out_t, "prim": out_p, "position": pos, "normal": nrm}

    def occluded(self, points_a, points_b):
        """Whether anything blocks the open segment from ``a`` to ``b`` (points on
        surfaces must be offset by the caller, as :func:`offset_origin` does)."""
        a = np.ascontiguousarray(np.atleast_2d(points_a), dtype=np.float64)
        b = np.ascontiguousarray(np.atleast_2d(points_b), dtype=np.float64)
        d = b - a  # the segment as the ray's direction: t in (0, 1), as the renderer's
        end = np.full(a.shape[0], SEGMENT_END)
        blocked = self.embree_occluded(a.astype(np.float32), d.astype(np.float32),
                                       end.astype(np.float32))
        sph = np.empty(a.shape[0], np.bool_)
        _spheres_block_many(self.arrays, a, d, end, sph)
        return blocked | sph

    def check_camera(self, camera_doc: dict) -> None:
        """Refuse a camera that sees nothing: every probe ray misses, or it sits inside a
        closed opaque shape and sees only the back of its surface."""
        from .camera import Camera

        cam = Camera.from_dict(camera_doc, width=9, height=9)
        pix = np.arange(81)
        dirs = cam.rays(pix, np.full((81, 2), 0.5))
        o = np.tile(cam.position, (81, 1))
        hit = self.intersect(o, dirs)
        where = (f"the camera at {camera_doc['position']} looking at "
                 f"{camera_doc['look_at']}")
        if np.all(hit["prim"] < 0):
            raise SceneError(f"{self.source}: camera: {where} points at nothing: all 81 "
                             f"probe rays miss every shape; move or turn it towards the scene")
        if np.any(hit["prim"] < 0):
            return
        back = np.einsum("ij,ij->i", hit["normal"], dirs) > 0
        shapes = np.unique(self.prim_shape[hit["prim"]])
        if not np.all(back) or shapes.size != 1:
            return
        i = int(shapes[0])
        prim = int(hit["prim"][0])
        mat = self.arrays.mat_type[self.arrays.tri_mat[prim]] if prim < self.n_triangles \
            else self.arrays.mat_type[self.arrays.sph_mat[prim - self.n_triangles]]
        if mat == DIELECTRIC:
            return
        closed = prim >= self.n_triangles or _is_closed(*self.watertight[i])
        if closed:
            raise SceneError(
                f"{self.source}: camera: {where} is inside shapes[{i}], a closed shape whose "
                f"normals face outwards: every probe ray hits the back of its surface. Move "
                f"the camera out of it, or if it is a room give it inward normals (flip_normals, "
                f"add_box(..., inward=True), or sphere 'inward')")


def _is_closed(vertices, faces) -> bool:
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=True)
    return bool(mesh.is_watertight and mesh.volume > 0)


# ---- kernels -------------------------------------------------------------------------------
# Hot loops read scene arrays through locals and call only helpers on scalars and tuples:
# passing arrays (or tuples of arrays) into a compiled function inside a loop costs atomic
# reference count updates per call, which dominated the renderer's time. The two helpers
# that do take scene arrays (closest_hit, spheres_block) are inlined into their callers
# (inline="always"), so no call and no reference count is left in the loop.

@jit(python=False)
def ray_sphere(cx, cy, cz, r, o, d):
    """Nearest t > 0 where the ray o + t d meets the sphere, inf if none (``d`` of any
    length: t counts in units of it, so a segment o -> o + d is t in (0, 1))."""
    oc = (o[0] - cx, o[1] - cy, o[2] - cz)
    a = dot(d, d)
    b = dot(oc, d)
    c = dot(oc, oc) - r * r
    disc = b * b - a * c  # of a t² + 2 b t + c = 0
    if disc < 0.0:
        return np.inf
    sq = math.sqrt(disc)
    q = -(b + sq) if b > 0.0 else -(b - sq)  # stable roots q / a and c / q
    if q == 0.0:
        return np.inf
    t0 = q / a
    t1 = c / q
    if t0 > t1:
        t0, t1 = t1, t0
    if t0 > 0.0:
        return t0
    return t1 if t1 > 0.0 else np.inf


@jit(inline="always")
def sphere_point(cx, cy, cz, r, sign, o, d, t):
    """Hit position (projected back onto the sphere) and normal (times ``sign``)."""
    radial = normalize((o[0] + t * d[0] - cx, o[1] + t * d[1] - cy, o[2] + t * d[2] - cz))
    return (cx + r * radial[0], cy + r * radial[1], cz + r * radial[2]), scale(radial, sign)


@jit(inline="always")
def closest_hit(sc, sr, ss, p0, e1, e2, tn, n_tri, o, d, t_tri, q_tri, bu, bv):
    """The nearest surface along the ray o + t d (d unit): Embree's triangle ``q_tri`` (-1
    for none) at ``t_tri`` with barycentrics ``bu, bv``, or a nearer analytic sphere.

    Returns ``(prim, position, normal)``: ``prim`` indexes triangles then spheres
    (``n_tri + k``), -1 with NaN position and normal when nothing is hit.
    """
    best = t_tri if q_tri >= 0 else np.inf
    k_best = -1
    for k in range(sr.shape[0]):
        t = ray_sphere(sc[k, 0], sc[k, 1], sc[k, 2], sr[k], o, d)
        if t < best:
            best = t
            k_best = k
    if k_best >= 0:
        k = k_best
        p, n = sphere_point(sc[k, 0], sc[k, 1], sc[k, 2], sr[k], ss[k], o, d, best)
        return n_tri + k, p, n
    if q_tri >= 0:
        q = q_tri
        p = (p0[q, 0] + bu * e1[q, 0] + bv * e2[q, 0], p0[q, 1] + bu * e1[q, 1] + bv * e2[q, 1],
             p0[q, 2] + bu * e1[q, 2] + bv * e2[q, 2])
        return q, p, (tn[q, 0], tn[q, 1], tn[q, 2])
    return -1, (np.nan, np.nan, np.nan), (np.nan, np.nan, np.nan)


@jit(inline="always")
def spheres_block(sc, sr, o, d, tmax):
    """Whether an analytic sphere meets the ray o + t d at some 0 < t < tmax (``d`` of any
    length, see :func:`ray_sphere`)."""
    for k in range(sr.shape[0]):
        if ray_sphere(sc[k, 0], sc[k, 1], sc[k, 2], sr[k], o, d) < tmax:
            return True
    return False


@jit(inline="always")
def offset_origin(eps, p, n, w):
    """``p`` moved ``eps`` along ``n`` to the side direction ``w`` leaves towards."""
    s = eps if dot(n, w) > 0.0 else -eps
    return madd(p, n, s)


@jit
def _finish_hits(sph_c, sph_r, sph_sign, p0, e1, e2, tn, n_tri, o, d, tfar, prim, u, v, out_t,
                 out_p, pos, nrm):
    # the scene's arrays it reads, not all of them: the entry point Python calls unboxes
    # every array it is given (each render's camera check calls this)
    for i in range(o.shape[0]):
        oi = (o[i, 0], o[i, 1], o[i, 2])
        di = (d[i, 0], d[i, 1], d[i, 2])
        q, p, n = closest_hit(sph_c, sph_r, sph_sign, p0, e1, e2, tn, n_tri, oi, di,
                              np.float64(tfar[i]), prim[i], np.float64(u[i]), np.float64(v[i]))
        out_p[i] = q
        out_t[i] = dot(sub(p, oi), di) if q >= 0 else np.inf
        for k in range(3):
            pos[i, k] = p[k]
            nrm[i, k] = n[k]


@jit
def _spheres_block_many(G, a, d, tmax, out):
    sph_c, sph_r = G.sph_c, G.sph_r
    for i in range(a.shape[0]):
        out[i] = spheres_block(sph_c, sph_r, (a[i, 0], a[i, 1], a[i, 2]),
                               (d[i, 0], d[i, 1], d[i, 2]), tmax[i])
