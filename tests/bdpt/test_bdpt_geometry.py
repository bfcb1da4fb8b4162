"""Ray queries against real Embree and the analytic spheres; the camera; the lights."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import bdpt
from bdpt.camera import Camera
from bdpt.geometry import Geometry
from bdpt.lights import sample_points

RNG = np.random.default_rng(7)


def _dirs(n):
    d = RNG.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_box_hits_match_the_slab_distances_and_never_leak():
    """200 000 rays from random points inside the closed furnace box: Embree (robust mode)
    misses none, and the recomputed float64 hit lies on the box at the analytic slab
    distance (float32 traversal: 1e-5 of the box size)."""
    geo = Geometry(bdpt.scenes.get("furnace"))
    n = 200_000
    o = RNG.uniform(-0.99, 0.99, size=(n, 3))
    d = _dirs(n)
    hit = geo.intersect(o, d)
    assert np.all(hit["prim"] >= 0)
    t_slab = np.min(np.where(d > 0, (1 - o) / d, (-1 - o) / d), axis=1)
    np.testing.assert_allclose(hit["t"], t_slab, atol=2e-5)
    assert np.allclose(np.abs(hit["position"]).max(axis=1), 1.0, atol=1e-12)
    # the normals face inward, towards the ray's origin
    assert np.all(np.einsum("ij,ij->i", hit["normal"], d) < 0)


def test_sphere_hits_are_exact_from_outside_and_inside():
    scene = (bdpt.Scene("s").add_material("w", "diffuse")
             .add_sphere((0.5, -0.2, 0.1), 0.7, "w", emission=1.0)
             .set_camera((0, 0, 5), (0, 0, 0)))
    geo = Geometry(scene)
    c, r = np.array([0.5, -0.2, 0.1]), 0.7
    for inside in (False, True):
        n = 20_000
        o = c + (RNG.uniform(-0.3, 0.3, (n, 3)) if inside else _dirs(n) * 3.0)
        d = _dirs(n) if inside else (c + _dirs(n) * 0.5 - o)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        hit = geo.intersect(o, d)
        oc = o - c
        b = np.einsum("ij,ij->i", oc, d)
        disc = b**2 - (np.einsum("ij,ij->i", oc, oc) - r**2)
        t = -b - np.sqrt(disc) if not inside else -b + np.sqrt(disc)
        assert np.all(hit["prim"] == 0)
        np.testing.assert_allclose(hit["t"], t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(hit["position"] - c, axis=1), r, rtol=1e-14)


def test_occlusion_agrees_with_closest_hits():
    geo = Geometry(bdpt.scenes.get("glass_sphere"))
    n = 50_000
    a = RNG.uniform([-0.9, 0.1, -0.9], [0.9, 1.9, 2.1], (n, 3))
    b = RNG.uniform([-0.9, 0.1, -0.9], [0.9, 1.9, 2.1], (n, 3))
    d = b - a
    dist = np.linalg.norm(d, axis=1)
    hit = geo.intersect(a, d)
    blocked = geo.occluded(a, b)
    clear = hit["t"] > dist * (1 + 1e-5)
    closer = hit["t"] < dist * (1 - 1e-5)
    assert np.all(blocked[closer]) and not np.any(blocked[clear])
    assert 0.05 < closer.mean() < 0.95  # both cases occur (the ball and the light block)


def test_the_connections_sphere_test_agrees_with_the_walks():
    """connect tests its shadow segments against the spheres without branches, so that
    its loop over a block of paths is vectorised; it must decide exactly as
    geometry.spheres_block, the scalar test (segments from outside, from inside, grazing,
    ending short of the sphere and ending inside it)."""
    from bdpt import connect as C
    from bdpt.geometry import SEGMENT_END, _spheres_block_many

    geo = Geometry(bdpt.scenes.get("glass_sphere"))
    G = geo.arrays
    c, r = G.sph_c[0], G.sph_r[0]
    n = C.BLOCK
    for case in range(6):
        o = c + _dirs(n) * r * RNG.uniform(0.2, 3.0, (n, 1))  # inside and outside
        q = c + _dirs(n) * r * RNG.uniform(0.2, 3.0, (n, 1))
        if case == 5:  # grazing: through points a hair inside and outside the surface
            q = c + _dirs(n) * r * (1 + RNG.uniform(-1e-9, 1e-9, (n, 1)))
        d = q - o
        work = np.zeros(C._WORK * C._ROW)
        for a in range(3):
            work[(C._OO + a) * C._ROW:(C._OO + a) * C._ROW + n] = o[:, a]
            work[(C._OD + a) * C._ROW:(C._OD + a) * C._ROW + n] = d[:, a]
        work[C._OFLAG * C._ROW:C._OFLAG * C._ROW + n] = C._RAY
        C._sphere_blocks(c[0], c[1], c[2], r, n, work)
        got = work[C._OFLAG * C._ROW:C._OFLAG * C._ROW + n] == C._SKIP
        want = np.empty(n, np.bool_)
        _spheres_block_many(G, o, d, np.full(n, SEGMENT_END), want)
        np.testing.assert_array_equal(got, want)
        assert 0 < want.sum() < n  # both answers occur


def test_two_threads_give_the_same_answers_as_one():
    scene = bdpt.scenes.get("glass_sphere")
    o = RNG.uniform(-0.9, 0.9, (100_000, 3)) + [0, 1, 0.5]
    d = _dirs(100_000)
    one = Geometry(scene, threads=1).intersect(o, d)
    two = Geometry(scene, threads=2).intersect(o, d)
    for k in one:
        np.testing.assert_array_equal(one[k], two[k])


# ---- camera --------------------------------------------------------------------------------

def test_camera_rays_project_back_to_their_pixels():
    cam = Camera((0.1, 0.2, 0.3), (1.0, -0.5, -2.0), up=(0, 1, 0), fov=50, width=13, height=7)
    pix = np.repeat(np.arange(13 * 7), 10)
    u = RNG.random((pix.size, 2)) * 0.98 + 0.01
    d = cam.rays(pix, u)
    np.testing.assert_array_equal(cam.pixel_of(cam.position + 3.7 * d), pix)
    assert np.all(cam.pixel_of(cam.position - d) == -1)  # behind the camera


def test_camera_importance_integrates_to_one_over_the_film():
    """∫ W_e(ω) cos θ dω = 1: on a 400 x 300 midpoint grid of the film plane
    (dω = cos³θ dA at distance 1) the sum is exact up to rounding, since W_e cos θ dω
    = dA / A."""
    cam = Camera((0, 0, 0), (0, 0, -1), fov=70, width=4, height=3)
    tan_h = np.tan(np.radians(35))
    tan_w = tan_h * 4 / 3
    x = ((np.arange(400) + 0.5) / 400 * 2 - 1) * tan_w
    y = ((np.arange(300) + 0.5) / 300 * 2 - 1) * tan_h
    xx, yy = np.meshgrid(x, y)
    d = np.stack([xx, yy, -np.ones_like(xx)], -1).reshape(-1, 3)
    cos = 1 / np.linalg.norm(d, axis=1)
    d = d * cos[:, None]
    dA = (2 * tan_w / 400) * (2 * tan_h / 300)
    total = np.sum(cam.importance(d) * cos * cos**3 * dA)
    assert total == pytest.approx(1.0, rel=1e-12)
    assert cam.film_area == pytest.approx(4 * tan_w * tan_h)


# ---- lights --------------------------------------------------------------------------------

def _two_lights():
    return (bdpt.Scene("lights").add_material("w", "diffuse")
            .add_quad((-1, 2, -1), (2, 0, 0), (0, 0, 2), "w", emission=1.0)   # area 4
            .add_sphere((0, 0.5, 0), 0.25, "w", emission=(6.0, 3.0, 0.0), inward=True)
            .set_camera((0, 1, 3), (0, 1, 0)))


def test_lights_are_chosen_by_power_and_sampled_uniformly_by_area():
    """Choice frequencies against power / total power (binomial, 1e-4); points uniform on
    the quad (chi-square over a 6 x 6 grid, p > 1e-3) and on the sphere (z uniform:
    chi-square over 10 bins); densities pmf / area."""
    geo = Geometry(_two_lights())
    n = 100_000
    pos, nrm, prim, pdf = sample_points(geo, RNG.random((n, 2)))
    quad = prim < geo.n_triangles
    p_quad = 4.0 / (4.0 + 4 * np.pi * 0.25**2 * 3.0)  # power ∝ area × mean radiance
    assert stats.binomtest(int(quad.sum()), n, p_quad).pvalue > 1e-4
    np.testing.assert_allclose(pdf[quad], p_quad / 4.0)
    np.testing.assert_allclose(pdf[~quad], (1 - p_quad) / (4 * np.pi * 0.25**2))
    q = pos[quad]
    assert np.allclose(q[:, 1], 2.0)
    counts, _, _ = np.histogram2d(q[:, 0], q[:, 2], bins=6, range=[[-1, 1], [-1, 1]])
    assert stats.chisquare(counts.ravel()).pvalue > 1e-3
    s = pos[~quad] - [0, 0.5, 0]
    np.testing.assert_allclose(np.linalg.norm(s, axis=1), 0.25, rtol=1e-12)
    counts, _ = np.histogram(s[:, 2] / 0.25, bins=10, range=(-1, 1))
    assert stats.chisquare(counts).pvalue > 1e-3
    # inward sphere: normals point to the centre; the quad's normal is its winding's
    np.testing.assert_allclose(nrm[~quad], -s / 0.25, atol=1e-12)
    np.testing.assert_allclose(nrm[quad], np.tile([0, -1, 0], (quad.sum(), 1)), atol=1e-12)
