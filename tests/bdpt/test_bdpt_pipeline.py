"""The render pipeline's plumbing: chunks, threads and the float32 ray buffers the kernels
pack for Embree, each checked against the plain NumPy it replaces."""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import sys
import threading

import numpy as np
import pytest

import bdpt
import lowdisc
from bdpt._jit import bind, type_key
from bdpt.camera import Camera
from bdpt.connect import BLOCK, connect, resolve, scratch_size, slot_count
from bdpt.geometry import EMBREEX_TFAR, Geometry, chunk_workers, run_chunks
from bdpt.subpaths import start, step
from bdpt.wavefront import trace_chunk

# the module (the name bdpt.render is the function), imported here, not found imported
RENDER = importlib.import_module("bdpt.render")

RNG = np.random.default_rng(11)


def _tracer(name, n, *, threads=1, chunk=1024, kmax=None):
    scene = bdpt.scenes.get(name)
    kmax = scene.render_settings["kmax"] if kmax is None else kmax
    geo = Geometry(scene, threads=threads)
    cam = Camera.from_dict(scene.camera, width=32, height=32)
    on = RENDER.enabled_strategies(kmax, True)
    sampler = lowdisc.samplers.get("mc", spp=4, seed=3)
    return RENDER._Tracer(geo, cam, sampler, kmax, on, 0, threads, n, chunk=chunk)


def _packed(ER, LR, lo, hi):
    """The rays of subpaths ``lo .. hi`` as the kernels must pack them for Embree, in plain
    NumPy: the active eye rays by subpath, then the active light rays."""
    want = [lo + np.flatnonzero(r.active[lo:hi]) for r in (ER, LR)]
    rows = np.concatenate(want)
    o = np.concatenate([r.o[w] for r, w in zip((ER, LR), want, strict=True)])
    d = np.concatenate([r.d[w] for r, w in zip((ER, LR), want, strict=True)])
    return want[0].size, rows, o.astype(np.float32), d.astype(np.float32)


def _check_packed(ne, m, store, lo, hi):
    want_ne, rows, o, d = _packed(store.ER, store.LR, lo, hi)
    assert (ne, m) == (want_ne, rows.size)
    got_rows, o32, d32, t32 = store.rays
    np.testing.assert_array_equal(got_rows[:m], rows)
    np.testing.assert_array_equal(o32[:m], o)
    np.testing.assert_array_equal(d32[:m], d)
    assert np.all(t32[:m] == EMBREEX_TFAR)


def test_start_and_step_pack_the_rays_they_make_as_numpy_gathers_them():
    """Each kernel packs a ray as it makes it (step in place over the rows it reads): at
    every depth, the rows and float32 rays NumPy gathers from the ray states; start
    packs a range's eye rays from row 0 whatever the range."""
    n, lo = 700, 60
    tr = _tracer("glass_sphere", n)
    pixel = RNG.integers(0, 32 * 32, n)
    u = tr._samples(pixel, RNG.integers(0, 4, n))
    store = tr._store(n)
    E, ER, L, LR = store.E, store.ER, store.L, store.LR
    rows, o32, d32, t32 = store.rays
    args = (tr.G, tr.cam.array, pixel, u, E, ER, L, LR, tr.max_eye, tr.max_light)
    _check_packed(*start(*args, lo, n, rows, o32, d32, t32), store, lo, n)
    ne, m = start(*args, 0, n, rows, o32, d32, t32)
    _check_packed(ne, m, store, 0, n)
    assert ne == n and m > n // 2  # every path an eye ray, most a light ray
    depths = 0
    while m:
        tfar, prim, bu, bv = tr.geo.trace_hits(o32[:m], d32[:m], t32[:m])
        ne, m = step(tr.G, tr.cam.array, u, rows, tfar, prim, bu, bv, ne, m, E, ER, L, LR,
                     tr.max_eye, tr.max_light, o32, d32, t32)
        _check_packed(ne, m, store, 0, n)
        depths += 1
    assert depths >= tr.kmax  # the walks went the whole way


def test_connect_packs_shadow_rays_by_block_and_strategy_and_resolve_matches_numpy():
    """Shadow rays are packed block by block of paths, within a block strategy by strategy
    and path by path, each with what it decides; each path's rays come in the same order
    however the paths are cut into chunks; and applying Embree's answers is NumPy's
    unbuffered add and masked assignment (in packing order)."""
    n = 600
    tr = _tracer("glass_sphere", n)
    kmax, S = tr.kmax, slot_count(tr.kmax)
    E, L = tr.walk(RNG.integers(0, 32 * 32, n), RNG.integers(0, 4, n))

    def run(lo, hi, out):
        own, splat, splat_to = out
        chunk = tr._chunk_buffers(hi - lo, S)  # the tracer's own buffers for the range
        rays, pending = chunk["shadow"], chunk["pending"]
        m = connect(tr.G, tr.cam.array, kmax, tr.enabled, 0, E, L, lo, hi, own, splat,
                    splat_to, *rays, pending, np.zeros(n, np.int32),
                    np.zeros(scratch_size(kmax)))
        return [a[:m] for a in rays + pending]

    def film_arrays():
        return np.zeros((n, 3)), np.full((n, kmax, 3), np.nan), np.zeros((n, kmax), np.int32)

    whole_out, parts_out = film_arrays(), film_arrays()
    whole = run(0, n, whole_out)
    m = whole[0].shape[0]
    row, splat_index, c = whole[3:]
    assert m > n  # several shadow rays a path
    block = row // BLOCK
    assert np.all(np.diff(block) >= 0) and block[-1] == (n - 1) // BLOCK
    strategies = int(tr.enabled[1:].sum())  # those with s >= 1 cast shadow rays
    for b in range(block[-1] + 1):
        # a run of rising rows (paths) a strategy: at most one run each
        runs = 1 + np.count_nonzero(np.diff(row[block == b]) <= 0)
        assert strategies // 2 < runs <= strategies, (b, runs, strategies)
    splats = splat_index >= 0
    assert 0 < splats.sum() < m and np.all(splat_index < kmax)
    # a splat's ray is marked where its contribution waits in the film arrays
    assert np.all(whole_out[2][row[splats], splat_index[splats]] >= 0)
    assert whole_out[2].max() < 32 * 32 and (whole_out[2] >= 0).sum() == splats.sum()
    parts = [run(lo, hi, parts_out) for lo, hi in ((0, 250), (250, 251), (251, n))]
    # the same rays, each path's in the same order: a stable sort by path makes them equal
    cut = [np.concatenate([p[k] for p in parts]) for k in range(6)]
    by_path, cut_by_path = np.argsort(row, kind="stable"), np.argsort(cut[3], kind="stable")
    for k in range(6):
        np.testing.assert_array_equal(cut[k][cut_by_path], whole[k][by_path])
    for a, b in zip(parts_out, whole_out, strict=True):
        np.testing.assert_array_equal(a, b)

    own, splat_to = whole_out[0], whole_out[2]
    occluded = np.where(RNG.random(m) < 0.4, 0, -1).astype(np.int32)
    clear = occluded < 0
    want_own, want_to = own.copy(), splat_to.copy()
    np.add.at(want_own, row[clear & ~splats], c[clear & ~splats])
    want_to[row[~clear & splats], splat_index[~clear & splats]] = -1
    resolve(occluded, (row, splat_index, c), m, own, splat_to)
    np.testing.assert_array_equal(own, want_own)
    np.testing.assert_array_equal(splat_to, want_to)


def test_chunks_and_threads_leave_a_batch_unchanged():
    n = 1500
    pixel_ids = np.arange(n, dtype=np.int64)
    bufs, rays = [], []
    for threads, chunk in ((1, 1500), (2, 97), (2, 1024)):
        tr = _tracer("glass_sphere", n, threads=threads, chunk=chunk)
        buf = np.zeros((2, 32 * 32, 3))
        tr.accumulate(tr.trace(pixel_ids, 32 * 32), 0, buf)
        bufs.append(buf)
        rays.append((tr.rays, tr.invalid))
    for b, r in zip(bufs[1:], rays[1:], strict=True):
        np.testing.assert_array_equal(b, bufs[0])
        assert r == rays[0]


def test_run_chunks_covers_the_range_in_order_on_several_threads():
    threads = set()
    out = run_chunks(lambda lo, hi: threads.add(threading.get_ident()) or (lo, hi), 1000, 2, 64)
    # whole chunks up to the last whole chunk start before 1000 - 2 * 64, then quarters
    want = [(lo, lo + 64) for lo in range(0, 832, 64)] + [
        (lo, min(lo + 16, 1000)) for lo in range(832, 1000, 16)]
    assert 1 <= len(threads) <= 2 and out == want
    assert run_chunks(lambda lo, hi: (lo, hi), 1000, 1, 64) == [
        (lo, min(lo + 64, 1000)) for lo in range(0, 1000, 64)]  # one thread: no one waits
    assert run_chunks(lambda lo, hi: (lo, hi), 10, 4, 64) == [(0, 10)]
    assert run_chunks(lambda lo, hi: (lo, hi), 0, 2, 64) == []

    def fail(lo, hi):
        if lo == 320:
            raise ValueError("chunk 5")
        return lo

    with pytest.raises(ValueError, match="chunk 5"):
        run_chunks(fail, 1000, 2, 64)


@pytest.mark.parametrize("kmax", [1, 4])
def test_the_memory_check_prices_exactly_what_the_tracer_allocates(kmax):
    # render's memory check sizes a sample from the storage definitions; a field added to
    # the subpaths or the tracer's buffers without it would make this fail.
    leaves = RENDER._leaves

    n, chunk = 37, 16  # three chunks a batch, two of them in flight at once
    tr = _tracer("glass_sphere", n, threads=2, chunk=chunk, kmax=kmax)
    batch, stores = list(leaves(tr.results)), list(leaves(tr.stores))
    assert len(tr.stores) == chunk_workers(n, 2, chunk) == 2
    assert sum(a.nbytes for a in batch) == n * RENDER._batch_sample_bytes(kmax)
    assert sum(a.nbytes for a in stores) == 2 * (chunk * RENDER._chunk_sample_bytes(
        tr.max_eye, tr.max_light, tr.slots) + 8 * scratch_size(kmax) + 128)  # + RTCRayHit
    assert (tr.max_eye, tr.max_light) == (kmax + 1, kmax)  # what the check assumes
    # every array the tracer holds is counted (none missed in the lists above)
    owned = {id(a) for name, v in vars(tr).items() if name != "G"  # the scene's arrays
             for a in leaves(v)}
    assert owned <= {id(a) for a in batch + stores} | {id(tr.enabled)}


@pytest.mark.parametrize("kmax", [1, 3, 6, 10, 40])
def test_the_default_batch_is_the_most_whole_chunks_that_fit_the_budget(kmax):
    r = RENDER
    batch, per_sample = r._default_batch(kmax), r._batch_bytes(kmax)
    assert batch % r._CHUNK == 0 and r._MIN_BATCH <= batch <= r._MAX_BATCH
    assert batch == r._MIN_BATCH or batch * per_sample <= r._BATCH_BYTES
    assert batch == r._MAX_BATCH or (batch + r._CHUNK) * per_sample > r._BATCH_BYTES


def test_bind_gives_the_function_the_dispatcher_would_run():
    m = 900
    occluded = np.where(RNG.random(m) < 0.5, 0, -1).astype(np.int32)
    pending = (np.sort(RNG.integers(0, 300, m)).astype(np.int32),
               RNG.integers(-1, 4, m).astype(np.int32), RNG.random((m, 3)))

    def film():
        return RNG.random((300, 3)), RNG.integers(-1, 50, (300, 4)).astype(np.int32)

    want = film()
    got = tuple(a.copy() for a in want)
    resolve(occluded, pending, m, *want)
    bind(resolve, occluded, pending, m, *got)(occluded, pending, m, *got)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


def _typed_values():
    """Values of many Numba types, several of the same type: arrays of every layout,
    read-only and unaligned ones, tuples, namedtuples, Python and NumPy scalars."""
    a = np.zeros((4, 6))
    ro = a.copy()
    ro.flags.writeable = False
    unaligned = np.frombuffer(np.zeros(8 * 8 + 1, np.uint8).data, np.float64, 8, 1)
    pair = bdpt.subpaths.RayState
    return [a, np.ones((2, 3)), a.T, a[:, ::2], a[0], a[:, 0], ro, unaligned,
            np.zeros(5, np.float32), np.zeros(5, np.int32), np.zeros(5, np.bool_),
            np.zeros((2, 2, 2)), np.zeros(3, np.complex128), (a, 1), (np.ones((3, 3)), 7),
            (a, 1.0), (), pair(a, a, a, a[0]), pair(a, a, a, a[:, 0]), 1, -5, 2**62,
            2**63 - 1, 1.5, True, False, np.float32(1.0), np.float64(2.0), np.int32(3),
            np.int64(4), np.bool_(True)]


def test_the_type_key_is_as_fine_as_numbas_types():
    """bind keeps its bindings by type_key, and calls them unchecked: values with equal
    keys must have equal Numba types (the converse only costs a second binding)."""
    from numba import typeof

    values = _typed_values()
    keys = [type_key(v) for v in values]
    assert None not in keys
    for i, u in enumerate(values):
        for j, v in enumerate(values):
            if keys[i] == keys[j]:
                assert typeof(u) == typeof(v), (u, v)
    # arrays that differ only in layout, writeability or alignment are told apart
    assert len({keys[k] for k in (0, 2, 3, 6, 7)}) == 5
    # values Numba would type otherwise, or not at all, are not keyed
    assert type_key(2**63) is None and type_key((1, "x")) is None and type_key([1]) is None


def test_bind_keeps_a_binding_for_each_type_and_only_for_it():
    occluded = np.zeros(4, np.int32)
    pending = (np.zeros(4, np.int32), np.zeros(4, np.int32), np.zeros((4, 3)))
    own, splat_to = np.zeros((2, 3)), np.zeros((2, 4), np.int32)
    first = bind(resolve, occluded, pending, 0, own, splat_to)
    assert bind(resolve, occluded.copy(), pending, 3, own.copy(), splat_to) is first
    other = bind(resolve, occluded, pending, 0, np.zeros((2, 6))[:, ::2], splat_to)
    assert other is not first and other.__name__ == first.__name__


def test_an_edit_to_a_called_kernel_compiles_its_callers_again(tmp_path):
    """Numba checks a cached kernel against its own file alone; bdpt's kernels are also
    stamped with a digest of the package, so a cached caller of an edited kernel in
    another module is compiled again, not run with the old callee. Checked on a copy of
    the package: offset_origin (geometry.py) calls madd (_vec.py), whose sign is flipped
    between the second and third runs."""
    import shutil
    import subprocess

    root = tmp_path / "src"
    shutil.copytree(os.path.dirname(bdpt.__file__), root / "bdpt",
                    ignore=shutil.ignore_patterns("__pycache__", "experiments", "scenes"))
    (root / "bdpt" / "__init__.py").write_text("")  # the kernels' modules alone
    code = ("from bdpt.geometry import offset_origin as f; "
            "p = f(0.5, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 1.0)); "
            "print(sum(f.stats.cache_hits.values()), p[2])")
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(tmp_path / "nbc")}

    def run():
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, timeout=600, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.split()

    assert run() == ["0", "0.5"]  # compiled
    assert run() == ["1", "0.5"]  # loaded from the cache
    vec = root / "bdpt" / "_vec.py"
    plus = "(a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])"
    assert vec.read_text().count(plus) == 1  # madd's body
    vec.write_text(vec.read_text().replace(plus, plus.replace("+", "-")))
    assert run() == ["0", "-0.5"]  # compiled again, with the edited madd


_ASIDE = """
import numpy as np
from numba.core import event
from bdpt._jit import compile_aside, compiled
from bdpt.geometry import offset_origin as f

args = (0.5, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
before = compiled(f, *args)
aside = compile_aside([(f, args)])
print(before, aside.join(), compiled(f, *args), len(f.overloads))
with event.install_recorder("numba:compile") as rec:
    p = f(*args)
print(sum(f.stats.cache_hits.values()), len(rec.buffer), p[2], compile_aside([(f, args)]))
"""


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="one CPU: nothing compiles aside")
def test_compile_aside_compiles_in_a_child_into_the_cache_this_process_loads(tmp_path):
    import subprocess

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", _ASIDE], env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    first, second = proc.stdout.splitlines()
    # not compiled, then compiled and saved by the child (none in this process) ...
    assert first.split() == ["False", "True", "True", "0"]
    # ... and loaded from the cache, compiling nothing; nothing left to compile aside
    assert second.split() == ["1", "0", "0.5", "None"]


_COLD_RENDER = """
import collections, hashlib, json
from numba.core import event
import bdpt


compiled = collections.Counter()


class Count(event.Listener):
    def on_start(self, ev):
        pass

    def on_end(self, ev):
        f = ev.data["dispatcher"].py_func
        compiled[f.__module__ + "." + f.__qualname__] += 1


event.register("numba:compile", Count())
r = bdpt.render("glass_sphere", sampler="rqmc-padded", spp=2, m=2, width=16, height=12,
                seed=4)
print(json.dumps(compiled))
print(hashlib.sha256(r.image.tobytes()).hexdigest())
"""


def test_a_cold_render_compiles_the_connections_and_first_depth_aside(tmp_path):
    """On a cold cache the render compiles the chunk kernel's connections and first depth
    in a child process (_Tracer.compile_aside, wavefront.callees): this process then
    compiles neither, every kernel once, and the image is the one of kernels compiled
    here."""
    import subprocess

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", _COLD_RENDER], env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    counts, digest = proc.stdout.splitlines()[-2:]
    counts = json.loads(counts)
    if len(os.sched_getaffinity(0)) >= 2:
        assert "bdpt.connect._connect" not in counts and "bdpt.subpaths._start" not in counts
    assert counts["bdpt.subpaths.extend"] == 1 and counts["bdpt.wavefront.trace_chunk"] == 1
    assert [k for k, c in counts.items() if k.startswith("bdpt.") and c > 1] == []
    here = bdpt.render("glass_sphere", sampler="rqmc-padded", spp=2, m=2, width=16,
                       height=12, seed=4)
    assert hashlib.sha256(here.image.tobytes()).hexdigest() == digest


def test_a_render_on_two_threads_runs_under_the_workqueue_threading_layer():
    """Numba's workqueue layer (the one always present) aborts the process when parallel
    kernels, such as the samplers', run on two threads at once: the renderer calls them
    from one thread only, whatever its thread count."""
    import subprocess

    code = ("import numba, bdpt; "
            "r = bdpt.render('office', sampler='rqmc-padded', spp=4, m=4, width=64, "
            "height=32, threads=2, batch_size=4096, seed=1); "
            "print(numba.threading_layer(), r.spp_done, r.invalid)")
    env = {**os.environ, "NUMBA_THREADING_LAYER": "workqueue"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["workqueue", "4", "0"]


@pytest.mark.parametrize("stepwise", [False, True])
def test_every_call_of_a_bound_kernel_has_the_types_it_was_bound_for(monkeypatch, stepwise):
    """A bound kernel does not check the types of its arguments (bdpt._jit.bind), so
    every call a tracer makes must pass the types of its first: checked here on renders
    of every built-in scene, with and without light tracing, on two threads, with the
    chunks traced in one kernel call and step by step."""
    bound = RENDER._Tracer._bound
    seen = {}

    def checked(tracer, kernel, *args):
        types = tuple(kernel.typeof_pyval(a) for a in args)
        assert seen.setdefault((id(tracer), kernel), types) == types, kernel
        return bound(tracer, kernel, *args)

    monkeypatch.setattr(RENDER._Tracer, "_bound", checked)
    monkeypatch.setattr(RENDER._Tracer, "stepwise", stepwise)
    for name in bdpt.scenes.NAMES:
        for light_tracing in (False, True):
            bdpt.render(name, spp=2, width=16, height=12, kmax=3, threads=2, seed=1,
                        light_tracing=light_tracing, batch_size=150)
    want = {start, step, connect, resolve} if stepwise else {trace_chunk}
    assert {k for _, k in seen} == want


@pytest.mark.parametrize("name", bdpt.scenes.NAMES)
def test_a_chunk_in_one_kernel_call_is_the_chunk_step_by_step_bit_for_bit(monkeypatch, name):
    """trace_chunk makes in one call the steps the tracer can also drive from Python, each
    Embree query through Geometry's methods: the same image, rays and invalid count, with
    and without light tracing, on two threads (batches of 2560 samples: two whole chunks
    and two of quarter chunks, which end mid-pass, and a last batch of 2048)."""
    for light_tracing in (False, True):
        kw = dict(spp=3, width=48, height=32, threads=2, seed=4, light_tracing=light_tracing,
                  batch_size=2560)
        out = []
        for stepwise in (True, False):
            monkeypatch.setattr(RENDER._Tracer, "stepwise", stepwise)
            out.append(bdpt.render(name, **kw))
        a, b = out
        np.testing.assert_array_equal(a.image, b.image)
        assert (a.rays, a.invalid) == (b.rays, b.invalid)
        assert a.image.sum() > 0
