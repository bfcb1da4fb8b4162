"""The kernels' own Embree queries (bdpt.embree) against embreex's run(), the reference
they replace: the same library, so the same answers bit for bit."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from bdpt_testing import sphere_furnace

import bdpt
from bdpt import embree
from bdpt.geometry import EMBREEX_TFAR, SEGMENT_END, Geometry

RNG = np.random.default_rng(23)


def _rays(geo, n):
    """Rays from anywhere in a box twice the scene's (rooms are closed: rays from outside
    them are the ones that can miss), in every direction: float32, as Embree takes them."""
    lo, hi = geo.bbox
    mid, half = (lo + hi) / 2, (hi - lo)
    o = RNG.uniform(mid - half, mid + half, (n, 3)).astype(np.float32)
    d = RNG.normal(size=(n, 3))
    return o, (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


@pytest.mark.parametrize("name", ["office", "glass_sphere"])
def test_closest_hits_are_embreex_run_without_distances(name):
    geo = Geometry(bdpt.scenes.get(name))
    o, d = _rays(geo, 5000)
    t32 = np.full(o.shape[0], EMBREEX_TFAR, np.float32)
    tfar, prim, u, v = geo.trace_hits(o, d, t32)
    ref = geo.embreex_scene().run(o, d, output=1)
    assert tfar is t32  # written in place: no copy
    for got, key in ((tfar, "tfar"), (prim, "primID"), (u, "u"), (v, "v")):
        np.testing.assert_array_equal(got, ref[key])
    assert 0.1 < (prim >= 0).mean() < 0.9  # both hits and misses were asked


@pytest.mark.parametrize("name", ["office", "glass_sphere"])
def test_occlusion_is_embreex_run_on_segments(name):
    """Shadow rays as the connections make them: the segment between two points as the
    direction, stopping at SEGMENT_END (and some at random lengths)."""
    geo = Geometry(bdpt.scenes.get(name))
    a, _ = _rays(geo, 4000)
    b, _ = _rays(geo, 4000)
    d = (b - a).astype(np.float32)
    t = np.where(RNG.random(4000) < 0.5, SEGMENT_END, RNG.random(4000)).astype(np.float32)
    got = geo.trace_occluded(a, d, t)
    ref = geo.embreex_scene().run(a, d, dists=t, query="OCCLUDED")
    np.testing.assert_array_equal(got, ref)
    assert 0.05 < (got >= 0).mean() < 0.95


def test_without_triangles_every_ray_misses_and_none_is_blocked():
    geo = Geometry(sphere_furnace())
    assert geo.embree_handle == 0 and geo.embreex_scene() is None
    o, d = _rays(geo, 10)
    t32 = np.full(10, EMBREEX_TFAR, np.float32)
    tfar, prim, u, v = geo.trace_hits(o, d, t32)
    assert np.all(prim == -1) and np.all(tfar == EMBREEX_TFAR)
    assert not u.any() and not v.any()
    assert np.all(geo.trace_occluded(o, d, t32) == -1)


def test_the_ray_buffer_is_aligned_as_embree_requires():
    for _ in range(20):
        rh = embree.ray_buffer()
        assert rh.ctypes.data % 16 == 0 and rh.dtype == np.float32 and rh.size == 32


@pytest.mark.parametrize(("vertices", "faces", "message"), [
    (np.zeros((3, 2)), [[0, 1, 2]], "vertices must be"),
    (np.zeros((3, 3)), np.zeros((0, 3)), "F >= 1"),
    (np.zeros((3, 3)), [[0, 1, 3]], "faces index vertex 3 of 3"),
])
def test_a_triangle_scene_rejects_bad_arrays(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        embree.TriangleScene(vertices, faces)


@pytest.mark.skipif(sys.platform != "linux", reason="reads the process's memory map")
def test_the_library_is_the_one_embreex_loads():
    """One Embree in the process: the library bdpt.embree found is the one embreex's own
    extension modules linked."""
    import embreex.rtcore_scene  # noqa: F401

    with open("/proc/self/maps") as fh:
        loaded = {os.path.realpath(line.split()[-1]) for line in fh if "embree4" in line}
    assert loaded == {os.path.realpath(embree.library_path())}


def test_kernels_calling_embree_load_from_numbas_cache(tmp_path):
    """The kernels name Embree's functions, which Numba's linker resolves in the library
    bdpt.embree loads: a second process must load the compiled kernels from the cache
    and answer as the first, which compiled them."""
    code = ("import numpy as np, bdpt; from bdpt import embree; "
            "from bdpt.geometry import Geometry, EMBREEX_TFAR; "
            "geo = Geometry(bdpt.scenes.get('office')); "
            "o = np.tile(np.float32([[0.0, 1.0, 0.0]]), (64, 1)); "
            "d = np.random.default_rng(1).normal(size=(64, 3)).astype(np.float32); "
            "t, p, u, v = geo.trace_hits(o, d, np.full(64, EMBREEX_TFAR, np.float32)); "
            "print(sum(embree.intersect.stats.cache_hits.values()), "
            "float(t[p >= 0].sum()), int((p >= 0).sum()))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, timeout=600) for _ in range(2)]
    for proc in runs:
        assert proc.returncode == 0, proc.stderr
    first, second = (proc.stdout.split() for proc in runs)
    assert first[0] == "0" and second[0] == "1"  # compiled, then loaded
    assert first[1:] == second[1:] and int(first[2]) == 64  # inside the office: all hit
