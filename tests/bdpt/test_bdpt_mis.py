"""Multiple importance sampling: for a path, the weights of all strategies sum to 1.

Paths come from the renderer's own eye random walk in a closed emissive box holding a
mirror ball and a glass ball, so they pass through delta vertices of both kinds. A path
x0 .. xk (x_j = z_{k-j}, ending on an emitting wall) is cut at every s = 0 .. k into the
light and eye subpaths that strategy (s, k + 1 - s) would have built — with the vertex
densities the walks store: the eye walk's ``pf`` is each vertex's eye-side density, its
``pr`` the light-side one — and the renderer's connection kernel weighs each cut. Only the
strategies of length k are switched on (a weight sums over the strategies of its own
length alone, so it does not change), and cut s then has exactly one, (s, k + 1 - s).
Setting every throughput α to 1 makes its weight the ratio of the weighted to the
unweighted contribution.

Tolerance: the walks and the connections compute every density from the vertex
positions with the same functions, so the weights sum to 1 up to float64 rounding over a
few dozen operations (1e-10; an error in the bookkeeping shows as O(1)).
"""

from __future__ import annotations

import importlib

import numpy as np
from bdpt_testing import specular_box

import bdpt
import lowdisc
from bdpt.camera import Camera
from bdpt.connect import connect, resolve, scratch_size, slot_count
from bdpt.geometry import Geometry
from bdpt.subpaths import allocate

# the module (the name bdpt.render is the function), imported here, not found imported
RENDER = importlib.import_module("bdpt.render")

KMAX = 6


def _tracer(scene, n):
    geo = Geometry(scene, threads=1)
    cam = Camera.from_dict(scene.camera)
    on = RENDER.enabled_strategies(KMAX, True)
    sampler = lowdisc.samplers.get("mc", spp=1, seed=7)
    return geo, cam, on, RENDER._Tracer(geo, cam, sampler, KMAX, on, 0, 1, n)


def _cuts(geo, E, i, k):
    """The k + 1 cuts of the path z0 .. zk of eye subpath ``i`` as a batch of subpaths."""
    G = geo.arrays
    E1, _ = allocate(k + 1, KMAX + 1)
    L1, _ = allocate(k + 1, KMAX + 1)
    x0, x1 = E.pos[i, k], E.pos[i, k - 1]
    n0, n1 = E.nrm[i, k], E.nrm[i, k - 1]
    d = x1 - x0
    dist = np.linalg.norm(d)
    w = d / dist
    light = G.prim_light[E.prim[i, k]]
    p_light = [G.light_pmf[light] / G.light_area[light],            # P_A(x0): light sampling
               max(n0 @ w, 0.0) / np.pi * abs(n1 @ w) / dist**2]     # x1 by emission
    for s in range(k + 1):
        t = k + 1 - s
        E1.cnt[s] = t
        for name in ("pos", "nrm", "prim", "pf", "pr", "rt", "dl", "wp", "cp"):
            getattr(E1, name)[s, :t] = getattr(E, name)[i, :t]
        E1.beta[s, :t] = 1.0
        L1.cnt[s] = s
        for j in range(s):
            z = k - j
            L1.pos[s, j], L1.nrm[s, j], L1.prim[s, j] = E.pos[i, z], E.nrm[i, z], E.prim[i, z]
            L1.dl[s, j] = E.dl[i, z]
            L1.pf[s, j] = p_light[j] if j < 2 else E.pr[i, z]
            L1.pr[s, j] = E.pf[i, z]
            L1.rt[s, j] = L1.pr[s, j] / L1.pf[s, j]
            L1.beta[s, j] = 1.0
            if j >= 1:  # the light walk's predecessor is the eye walk's successor
                back = E.pos[i, z + 1] - E.pos[i, z]
                dist = np.linalg.norm(back)
                L1.wp[s, j] = back / dist
                L1.cp[s, j] = abs(E.nrm[i, z + 1] @ back) / dist**3
    return E1, L1


def _cut_contributions(geo, cam, on, E1, L1, heuristic):
    """The red contribution of each cut s (its one strategy (s, k + 1 - s)) as the
    connection kernel weighs it with ``heuristic``, every shadow ray taken as clear."""
    n = E1.cnt.size
    k = n - 1
    s, t = np.indices(on.shape)
    on = on & (s + t - 1 == k)  # the path's length alone (module docstring)
    tracer = RENDER._Tracer  # the renderer's own buffers for n paths
    own, splat, splat_to, bad = tracer._batch_buffers(n, KMAX)[0]
    chunk = tracer._chunk_buffers(n, slot_count(KMAX))
    pending = chunk["pending"]
    m = connect(geo.arrays, cam.array, KMAX, on, heuristic, E1, L1, 0, n, own, splat,
                splat_to, *chunk["shadow"], pending, bad, np.zeros(scratch_size(KMAX)))
    resolve(np.full(m, -1, np.int32), pending, m, own, splat_to)
    assert bad.sum() == 0
    # the last cut is s = k, t = 1: light tracing, splatted
    last = splat[k, k - 1, 0] if splat_to[k, k - 1] >= 0 else 0.0
    return np.append(own[:k, 0], last)


def _weights(geo, cam, on, E1, L1):
    weighted, plain = (_cut_contributions(geo, cam, on, E1, L1, h) for h in (0, 2))
    w = np.divide(weighted, plain, out=np.zeros_like(plain), where=plain != 0)
    return w, plain


def test_mis_weights_of_all_strategies_sum_to_one_through_mirror_and_glass():
    scene = specular_box()
    n = 256
    geo, cam, on, tracer = _tracer(scene, n)
    pixel = np.arange(n, dtype=np.int64)
    E, _ = tracer.walk(pixel, np.zeros(n, np.int64))
    E = type(E)(*(a.copy() for a in E))
    tested = through_delta = zeroed = 0
    for i in range(n):
        for k in range(1, int(E.cnt[i])):
            if geo.arrays.prim_light[E.prim[i, k]] < 0:
                continue  # the path must end on a light (the spheres do not emit)
            E1, L1 = _cuts(geo, E, i, k)
            w, plain = _weights(geo, cam, on, E1, L1)
            delta = E.dl[i, 1:k + 1]
            # cut s connects x_{s-1} = z_{k-s+1} and x_s = z_{k-s}: impossible at a delta
            for s in range(k + 1):
                touches = (s >= 1 and E.dl[i, k - s + 1]) or (s <= k - 1 and E.dl[i, k - s])
                if touches:
                    assert plain[s] == 0.0 and w[s] == 0.0, (i, k, s)
                    zeroed += 1
            assert np.all(np.isfinite(w)) and np.all(w >= 0)
            assert abs(w.sum() - 1.0) < 1e-10, (i, k, w)
            tested += 1
            through_delta += bool(delta.any())
    assert tested > 300 and through_delta > 50 and zeroed > 50, (tested, through_delta, zeroed)


def test_mis_power_heuristic_weights_sum_to_one():
    """The same with squared ratios (the power heuristic, β = 2)."""
    scene = specular_box()
    n = 64
    geo, cam, on, tracer = _tracer(scene, n)
    pixel = np.arange(n, dtype=np.int64)
    E, _ = tracer.walk(pixel, np.zeros(n, np.int64))
    E = type(E)(*(a.copy() for a in E))
    tested = 0
    for i in range(n):
        k = int(E.cnt[i]) - 1
        if k < 2 or geo.arrays.prim_light[E.prim[i, k]] < 0:
            continue
        E1, L1 = _cuts(geo, E, i, k)
        power, plain = (_cut_contributions(geo, cam, on, E1, L1, h) for h in (1, 2))
        w = np.divide(power, plain, out=np.zeros_like(plain), where=plain != 0)
        assert abs(w.sum() - 1.0) < 1e-10
        tested += 1
    assert tested > 20


def test_render_of_the_specular_box_has_no_invalid_contributions():
    r = bdpt.render(specular_box(), spp=8, width=8, height=8, seed=2)
    assert r.invalid == 0 and np.all(np.isfinite(r.image)) and r.image.min() > 0
