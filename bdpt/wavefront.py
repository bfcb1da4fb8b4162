"""A chunk of samples traced in one kernel call: the wavefront of :mod:`bdpt.subpaths`
and :mod:`bdpt.connect` with Embree's queries made in place (:mod:`bdpt.embree`).

The steps are those the renderer would otherwise drive from Python, one kernel or
Embree call at a time: the first vertices and rays of every subpath (:func:`start`), then
per depth one closest-hit query of all the chunk's eye and light rays and the vertices
they make (:func:`step`), then every connection strategy (:func:`connect`), one
occlusion query of their shadow rays and what each decides (:func:`resolve`). Made in
one nogil call, they hold no GIL between depths, so no render thread waits for another
to give it back; the answers are the same bit for bit (a test renders both ways).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .connect import _connect, resolve
from .embree import intersect, occluded
from .subpaths import _start, extend, step

__all__ = ["callees", "trace_chunk"]


@jit
def trace_chunk(G, scene, cam_array, kmax, enabled, heuristic, pixel, u, n, E, ER, L, LR,
                max_eye, max_light, rays, hits, shadow, pending, blocked, scratch, rh,
                own, splat, splat_to, bad):
    """Trace samples ``0 .. n - 1`` of a chunk (pixels ``pixel``, sampler coordinates
    ``u``): their subpaths into ``E, ER, L, LR``, what each adds to the film into ``own,
    splat, splat_to`` and its invalid contributions into ``bad``; returns the number of
    rays traced.

    ``scene`` is the Embree scene's handle (:attr:`bdpt.geometry.Geometry.embree_handle`);
    ``rays`` and ``hits`` hold a depth's rays and Embree's answers (up to one eye and one
    light ray a sample), ``shadow``, ``pending`` and ``blocked`` the shadow rays (up to one
    a slot), ``scratch`` the connections' scratch and ``rh`` the
    :func:`~bdpt.embree.ray_buffer` of the calling thread.
    """
    rows, o32, d32, tf32 = rays
    prim, bu, bv = hits
    zero = np.int64(0)  # a literal 0 would type _start and _connect apart from Python's calls
    ne, m = _start(G, cam_array, pixel, u, E, ER, L, LR, max_eye, max_light, zero, n, rows,
                   o32, d32, tf32)
    traced = 0
    while m:
        traced += m
        intersect(scene, o32, d32, tf32, prim, bu, bv, m, rh)
        ne, m = step(G, cam_array, u, rows, tf32, prim, bu, bv, ne, m, E, ER, L, LR,
                     max_eye, max_light, o32, d32, tf32)
    so32, sd32, st32 = shadow
    m = _connect(G, cam_array, kmax, enabled, heuristic, E, L, zero, n, own, splat, splat_to,
                 so32, sd32, st32, pending, bad, scratch)
    if m:
        occluded(scene, so32, sd32, st32, blocked, m, rh)
        resolve(blocked, pending, m, own, splat_to)
    return traced + m


def callees(G, scene, cam_array, kmax, enabled, heuristic, pixel, u, n, E, ER, L, LR,
            max_eye, max_light, rays, hits, shadow, pending, blocked, scratch, rh, own, splat,
            splat_to, bad):
    """The large kernels :func:`trace_chunk` calls, each with arguments of the types the
    chunk kernel passes it when called with these: ``{name: (kernel, args)}``, for a
    cold compile to compile them first, in parallel (:func:`bdpt._jit.compile_aside`).
    Keep it in step with the kernel's body (a test compiles both ways and counts)."""
    rows, o32, d32, tf32 = rays
    prim, bu, bv = hits
    so32, sd32, st32 = shadow
    zero = np.int64(0)
    return {
        "connect": (_connect, (G, cam_array, kmax, enabled, heuristic, E, L, zero, n, own,
                               splat, splat_to, so32, sd32, st32, pending, bad, scratch)),
        "start": (_start, (G, cam_array, pixel, u, E, ER, L, LR, max_eye, max_light, zero, n,
                           rows, o32, d32, tf32)),
        # step's two calls, eye and light, have one signature
        "extend": (extend, (G, cam_array, u, rows, tf32, prim, bu, bv, E, ER, np.bool_(True),
                            max_eye, zero, zero, o32, d32, tf32, zero)),
    }
