"""The dimension layout: each decision has its own pair of dimensions, and each pair
drives only its decision."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import bdpt
import lowdisc
from bdpt.camera import Camera
from bdpt.dimensions import dims_needed, layout
from bdpt.geometry import Geometry

# the module (the name bdpt.render is the function), imported here, not found imported
RENDER = importlib.import_module("bdpt.render")


@pytest.mark.parametrize("kmax", range(1, 13))
def test_no_dimension_is_used_by_two_decisions(kmax):
    dims = [d for _, pair in layout(kmax) for d in pair]
    assert len(dims) == len(set(dims)), "a dimension is shared"
    assert sorted(dims) == list(range(dims_needed(kmax)))  # and none is wasted
    names = [name for name, _ in layout(kmax)]
    assert len(names) == len(set(names)) == 2 * kmax


def test_paper_interleaving():
    """Kollig and Keller 2002, Sec. 3.1: the first four dimensions decide the first vertex
    of each subpath, the next four the first scattering events."""
    lay = dict(layout(3))
    assert lay["eye: film point in the pixel"] == (0, 1)
    assert lay["light: point on a light"] == (2, 3)
    assert lay["eye: scattering at z1"] == (4, 5)
    assert lay["light: emission at y0"] == (6, 7)
    assert lay["eye: scattering at z2"] == (8, 9)
    assert lay["light: scattering at y1"] == (10, 11)


class _Perturbed(lowdisc.samplers.Sampler):
    """The mc sampler with some dimensions replaced: shows which decisions they drive."""

    name = "perturbed"

    def __init__(self, *, spp, seed, dims):
        super().__init__(spp=spp, seed=seed, m=1)
        self._base = lowdisc.samplers.get("mc", spp=spp, seed=seed)
        self._dims = list(dims)

    def _fill(self, pixel, index, out):
        out[:] = self._base.samples(pixel, index, out.shape[1])
        out[:, self._dims] = (out[:, self._dims] + 0.5) % 1.0


def _walks(sampler, kmax=4, n=64):
    scene = bdpt.scenes.get("furnace")
    geo = Geometry(scene, threads=1)
    on = RENDER.enabled_strategies(kmax, True)
    tracer = RENDER._Tracer(geo, Camera.from_dict(scene.camera), sampler, kmax, on,
                                   0, 1, n)
    E, L = tracer.walk(np.arange(n, dtype=np.int64), np.zeros(n, np.int64))
    return E.pos[:, :, :].copy(), L.pos[:, :, :].copy(), E.cnt.copy(), L.cnt.copy()


@pytest.mark.parametrize("decision", range(8))
def test_each_pair_moves_only_its_own_decision(decision):
    """Changing one decision's dims changes that subpath from the vertex it decides on and
    leaves the other subpath and every earlier vertex exactly as they were."""
    kmax = 4
    name, pair = layout(kmax)[decision]
    base = _walks(lowdisc.samplers.get("mc", spp=1, seed=3), kmax)
    moved = _walks(_Perturbed(spp=1, seed=3, dims=pair), kmax)
    eye = name.startswith("eye")
    depth = decision // 2
    # the vertex the decision places: z_{depth+1} on the eye side, y_depth on the light side
    first = depth + 1 if eye else depth
    own, other = (0, 1) if eye else (1, 0)
    np.testing.assert_array_equal(base[other], moved[other])
    np.testing.assert_array_equal(base[own][:, :first], moved[own][:, :first])
    assert np.all(base[2 + own] == moved[2 + own])  # the closed furnace: full-length walks
    assert not np.allclose(base[own][:, first], moved[own][:, first])
