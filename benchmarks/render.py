"""Renderer benchmark: ray throughput against raw embreex on the same rays, paths per
second, and equal-time RMSE against Mitsuba 3's path tracer on ``glass_sphere``.

Throughput. A render is repeated with every Embree query recorded (the same seed gives
the same rays; the recording render drives its steps from Python, which gives the same
image bit for bit, so that each query passes through Python); the recorded rays are then
traced again by embreex's ``run()`` alone, in calls of 2048 rays on as many threads as
the renderer used, each thread taking the next call when done with one — the ceiling the
renderer could reach if everything but ray casting were free (and the same ceiling
however the renderer cuts its calls). The ratio of the renderer's rays per second to that
ceiling is the issue's target. The renderer makes its queries from its kernels
(:mod:`bdpt.embree`), with less overhead a ray than ``run()``; the same rays traced by
those queries alone are a second ceiling, reported beside the first. Samples per
second count one eye and one light subpath with all their connections per sample.

Quality. A master image (BDPT, many samples, as independent replications so its own
per-pixel variance is known) is the reference; each renderer gets the same wall-clock
budget, and its RMSE to the master has the master's variance subtracted
(E|X - M|² = E|X - I|² + Var M). RMSEs are rescaled to exactly the budget by
sqrt(time / budget) (Monte Carlo error falls as 1/sqrt(time)). Mitsuba renders the same
scene converted to its format (``scalar_rgb``, path tracer, max_depth = kmax, Russian
roulette off, box pixel filter); a long Mitsuba render against the master shows the two
renderers converge to the same image.

Run ``python benchmarks/render.py [--quick] [--throughput-only]``; the table goes to
``benchmarks/results/render.md`` (``render-quick.md`` with --quick, ``render-throughput.md``
without the Mitsuba comparison). Mitsuba is optional
(``pip install mitsuba``): without it the comparison is skipped and the table says so.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import bdpt
from bdpt import embree
from bdpt._jit import bind
from bdpt.geometry import EMBREEX_TFAR, Geometry, default_threads, run_chunks
from bdpt.render import _Tracer
from lowdisc.files import write_text

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import result_path  # noqa: E402

# ---- throughput ------------------------------------------------------------------------------

class _Recorder:
    """Records every Embree query of the renderer (a benchmark-only wrapper); the
    renderer's threads call it concurrently, and ``list.append`` is atomic."""

    def __init__(self):
        self.calls = []

    def __enter__(self):
        self._orig = (Geometry.trace_hits, Geometry.trace_occluded)
        _Tracer.stepwise = True  # every query through the methods recorded here
        rec = self

        def recording(kind, query):
            def recorded(geo, o32, d32, t32):
                # closest-hit queries start from EMBREEX_TFAR: only occlusion distances vary
                rec.calls.append((kind, o32.copy(), d32.copy(),
                                  t32.copy() if kind == "occluded" else None))
                return query(geo, o32, d32, t32)
            return recorded

        Geometry.trace_hits = recording("intersect", self._orig[0])
        Geometry.trace_occluded = recording("occluded", self._orig[1])
        return self

    def __exit__(self, *exc):
        Geometry.trace_hits, Geometry.trace_occluded = self._orig
        _Tracer.stepwise = False


ROUNDS = 8  # alternating runs of the renderer and of raw embreex, the best of each kept
_RAW_CALL = 2048  # rays per embreex call of the ceiling: large enough, cache-friendly


def _work_list(calls):
    """The recorded rays as the ceilings trace them: each kind's rays in recording order,
    in calls of ``_RAW_CALL`` rays, ``(kind, o, d, tfar or None)`` each (however the
    renderer happened to cut its calls, so the ceiling is the same for every version of
    it)."""
    work = []
    for kind in ("intersect", "occluded"):
        mine = [c for c in calls if c[0] == kind]
        if not mine:
            continue
        o, d = (np.ascontiguousarray(np.concatenate([c[k] for c in mine])) for k in (1, 2))
        t = np.concatenate([c[3] for c in mine]) if kind == "occluded" else None
        work += [(kind, o[a:a + _RAW_CALL], d[a:a + _RAW_CALL],
                  None if t is None else t[a:a + _RAW_CALL])
                 for a in range(0, o.shape[0], _RAW_CALL)]
    return work


def _embreex_call(geo):
    """One call of embreex's run() on a work item."""
    emb = geo.embreex_scene()

    def call(kind, o, d, t):
        if kind == "intersect":
            emb.run(o, d, output=1)
        else:
            emb.run(o, d, dists=t, query="OCCLUDED")
    return call


def _query_buffers():
    """Answers of one call of the kernels' queries: tfar, prim, u, v and a ray buffer."""
    return (np.full(_RAW_CALL, EMBREEX_TFAR, np.float32), np.zeros(_RAW_CALL, np.int32),
            np.zeros(_RAW_CALL, np.float32), np.zeros(_RAW_CALL, np.float32),
            embree.ray_buffer())


def _kernel_call(geo, item):
    """One call of the queries the renderer's kernels make (:func:`bdpt.embree.intersect`,
    :func:`~bdpt.embree.occluded`), bound beforehand on the types of a work item, into
    buffers of the calling thread's own."""
    _, o, d, _ = item
    tf, prim, bu, bv, rh = _query_buffers()
    hits = bind(embree.intersect, geo.embree_handle, o, d, tf, prim, bu, bv, _RAW_CALL, rh)
    blocks = bind(embree.occluded, geo.embree_handle, o, d, tf, prim, _RAW_CALL, rh)
    own = threading.local()

    def call(kind, o, d, t):
        if not hasattr(own, "buffers"):
            own.buffers = _query_buffers()
        tf, prim, bu, bv, rh = own.buffers
        if kind == "intersect":
            tf.fill(EMBREEX_TFAR)
            hits(geo.embree_handle, o, d, tf, prim, bu, bv, o.shape[0], rh)
        else:
            blocks(geo.embree_handle, o, d, t, prim, o.shape[0], rh)
    return call


def _raw_embree(geo, work, threads, *, embreex=True):
    """Trace the recorded rays (:func:`_work_list`) with embreex's run() alone (or,
    ``embreex=False``, with the queries the renderer's kernels make), on ``threads``
    threads that each take the next call when done with one. Returns ``(rays, wall
    seconds, CPU seconds)``."""
    call = _embreex_call(geo) if embreex else _kernel_call(geo, work[0])

    def trace(lo, hi):  # one call: run_chunks hands out work items one at a time
        call(*work[lo])

    rays = sum(w[1].shape[0] for w in work)
    t0, c0 = time.perf_counter(), time.process_time()
    run_chunks(trace, len(work), threads, 1)
    return rays, time.perf_counter() - t0, time.process_time() - c0


def throughput(name, *, width, height, spp, kmax=None, light_tracing=None, threads,
               rounds=ROUNDS):
    """Renderer and raw embreex, measured alternately ``rounds`` times; the best of each
    (the machine may be shared, and the least disturbed run is the closest to its
    capability; the raw runs are the shorter, so with few rounds they are the likelier to
    find a quiet moment, which would bias the ratio down). CPU seconds are reported too:
    they depend less on other load."""
    scene = bdpt.scenes.get(name)
    kw = dict(width=width, height=height, spp=spp, kmax=kmax, light_tracing=light_tracing,
              seed=1, threads=threads)
    bdpt.render(scene, **{**kw, "width": 8, "height": 8, "spp": 2})  # compile / warm up
    with _Recorder() as rec:
        bdpt.render(scene, **kw)
    geo = Geometry(scene, threads=threads)
    work = _work_list(rec.calls)
    best = raw = own = None
    cpu_render = cpu_raw = cpu_own = np.inf
    for _ in range(rounds):
        c0 = time.process_time()
        r = bdpt.render(scene, **kw)
        cpu_render = min(cpu_render, time.process_time() - c0)
        best = r if best is None or r.seconds < best.seconds else best
        x = _raw_embree(geo, work, threads)
        cpu_raw = min(cpu_raw, x[2])
        raw = x if raw is None or x[1] < raw[1] else raw
        x = _raw_embree(geo, work, threads, embreex=False)
        cpu_own = min(cpu_own, x[2])
        own = x if own is None or x[1] < own[1] else own
    raw_rays, raw_s = raw[0], raw[1]
    assert raw_rays - best.rays == 81, (raw_rays, best.rays)  # + the camera check's probes
    samples = width * height * spp
    return {
        "scene": name, "resolution": f"{width}x{height}", "spp": spp,
        "kmax": best.settings["kmax"], "light_tracing": best.settings["light_tracing"],
        "threads": threads, "rays": best.rays, "seconds": best.seconds,
        "rays_per_s": best.rays / best.seconds, "raw_rays_per_s": raw_rays / raw_s,
        "ratio": (best.rays / best.seconds) / (raw_rays / raw_s),
        "cpu_ratio": cpu_raw / cpu_render,
        "own_rays_per_s": own[0] / own[1],
        "own_ratio": (best.rays / best.seconds) / (own[0] / own[1]),
        "own_cpu_ratio": cpu_own / cpu_render,
        "samples_per_s": samples / best.seconds,
        "samples_per_s_per_core": samples / best.seconds / threads,
        "cpu_samples_per_s": samples / cpu_render,
        "rays_per_sample": best.rays / samples,
    }


# ---- equal-time quality against Mitsuba 3 ------------------------------------------------------

def to_mitsuba(scene, width, height, kmax, tmpdir):
    """The scene as a Mitsuba 3 scene dictionary (triangles through PLY files)."""
    import mitsuba as mi
    import trimesh

    doc = scene.to_dict()
    cam = doc["camera"]
    d = {"type": "scene",
         "integrator": {"type": "path", "max_depth": kmax, "rr_depth": 1 << 20,
                        "hide_emitters": False},
         "sensor": {"type": "perspective", "fov": cam["fov"], "fov_axis": "y",
                    "to_world": mi.ScalarTransform4f().look_at(
                        origin=cam["position"], target=cam["look_at"], up=cam["up"]),
                    "film": {"type": "hdrfilm", "width": width, "height": height,
                             "rfilter": {"type": "box"}, "pixel_format": "rgb"},
                    "sampler": {"type": "independent", "sample_count": 1}}}
    bsdfs = {}
    for name, m in doc["materials"].items():
        if m["type"] == "diffuse":
            bsdfs[name] = {"type": "diffuse",
                           "reflectance": {"type": "rgb", "value": m["albedo"]}}
        elif m["type"] == "mirror":
            bsdfs[name] = {"type": "conductor", "material": "none",
                           "specular_reflectance": {"type": "rgb", "value": m["reflectance"]}}
        else:
            bsdfs[name] = {"type": "dielectric", "int_ior": m["ior"], "ext_ior": 1.0}
    for i, e in enumerate(doc["shapes"]):
        if e["type"] == "sphere":
            sh = {"type": "sphere", "center": e["center"], "radius": e["radius"],
                  "flip_normals": e["inward"]}
        else:
            v, f = scene.mesh_arrays(i)
            path = f"{tmpdir}/shape{i}.ply"
            trimesh.Trimesh(v, f, process=False).export(path)
            sh = {"type": "ply", "filename": path, "face_normals": True}
        sh["bsdf"] = bsdfs[e["material"]]
        if max(e.get("emission", [0.0])) > 0:
            sh["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": e["emission"]}}
        d[f"shape{i}"] = sh
    return d


def _corrected_rmse(img, master, master_var):
    mse = np.mean((img - master) ** 2) - np.mean(master_var)
    return float(np.sqrt(max(mse, 0.0)))


def quality(*, width, height, master_spp, master_reps, budget, threads):
    scene = bdpt.scenes.get("glass_sphere")
    kmax = scene.render_settings["kmax"]
    t0 = time.perf_counter()
    reps = [bdpt.render(scene, spp=master_spp // master_reps, seed=1000 + k, width=width,
                        height=height, threads=threads).image for k in range(master_reps)]
    master_s = time.perf_counter() - t0
    reps = np.array(reps)
    master = reps.mean(axis=0)
    master_var = reps.var(axis=0, ddof=1) / master_reps  # variance of the master mean
    out = {"resolution": f"{width}x{height}", "kmax": kmax, "master_spp": master_spp,
           "master_seconds": master_s, "budget_s": budget}

    # BDPT: calibrate spp for the budget, then render once; the calibration takes a few
    # batches (at 4 spp it was under one, its time mostly set-up and noise)
    cal_spp = 32
    cal = bdpt.render(scene, spp=cal_spp, seed=7, width=width, height=height,
                      threads=threads)
    spp = max(1, int(budget / cal.seconds * cal_spp))
    r = bdpt.render(scene, spp=spp, seed=8, width=width, height=height, threads=threads)
    e = _corrected_rmse(r.image, master, master_var)
    out["bdpt"] = {"spp": spp, "seconds": r.seconds, "rmse": e,
                   "rmse_at_budget": e * np.sqrt(r.seconds / budget)}
    try:
        import mitsuba as mi
    except ImportError:
        out["mitsuba"] = None
        return out
    mi.set_variant("scalar_rgb")
    with tempfile.TemporaryDirectory() as tmp:
        mscene = mi.load_dict(to_mitsuba(scene, width, height, kmax, tmp))
        mi.render(mscene, spp=1, seed=0)  # warm up
        t = time.perf_counter()
        mi.render(mscene, spp=16, seed=1)
        per_spp = (time.perf_counter() - t) / 16
        mspp = max(1, int(budget / per_spp))
        t = time.perf_counter()
        img = np.array(mi.render(mscene, spp=mspp, seed=2))[..., :3]
        ms = time.perf_counter() - t
        e = _corrected_rmse(img, master, master_var)
        out["mitsuba"] = {"version": mi.__version__, "variant": "scalar_rgb", "spp": mspp,
                          "seconds": ms, "rmse": e,
                          "rmse_at_budget": e * np.sqrt(ms / budget)}
        # consistency: Mitsuba with the master's samples per pixel against the master
        t = time.perf_counter()
        long = np.array(mi.render(mscene, spp=master_spp, seed=3))[..., :3]
        out["mitsuba"]["long_spp"] = master_spp
        out["mitsuba"]["long_rmse_to_master"] = _corrected_rmse(long, master, master_var)
        out["mitsuba"]["long_seconds"] = time.perf_counter() - t
        out["mitsuba"]["mean_radiance"] = long.mean(axis=(0, 1)).tolist()
    out["bdpt_mean_radiance"] = master.mean(axis=(0, 1)).tolist()
    out["rmse_ratio_bdpt_over_mitsuba"] = (out["bdpt"]["rmse_at_budget"]
                                           / out["mitsuba"]["rmse_at_budget"])
    return out


# ---- report -----------------------------------------------------------------------------------

def report(tp, q, quick):
    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = ["# Renderer benchmark" + (" (quick)" if quick else ""), "",
             f"Machine: {platform.machine()}, {default_threads()} usable cores, Python "
             f"{platform.python_version()}; load average at the end {load} (other work "
             f"shares the cores); run `python benchmarks/render.py"
             f"{' --quick' if quick else ''}`.", "",
             "## Ray throughput: the renderer against raw embreex on the same rays", "",
             "| scene | size | spp | kmax | LT | threads | rays/sample | renderer Mrays/s "
             "| raw embreex Mrays/s | ratio (target >= 0.50) | CPU-time ratio "
             "| raw Embree, the renderer's queries, Mrays/s | ratio to it | CPU-time ratio "
             "to it | k samples/s | k samples/s/core (target >= 80) "
             "| k samples per CPU-second |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in tp:
        lines.append(
            f"| {t['scene']} | {t['resolution']} | {t['spp']} | {t['kmax']} | "
            f"{'on' if t['light_tracing'] else 'off'} | {t['threads']} | "
            f"{t['rays_per_sample']:.1f} | {t['rays_per_s'] / 1e6:.2f} | "
            f"{t['raw_rays_per_s'] / 1e6:.2f} | {t['ratio']:.2f} | {t['cpu_ratio']:.2f} | "
            f"{t['own_rays_per_s'] / 1e6:.2f} | {t['own_ratio']:.2f} | "
            f"{t['own_cpu_ratio']:.2f} | "
            f"{t['samples_per_s'] / 1e3:.0f} | {t['samples_per_s_per_core'] / 1e3:.0f} | "
            f"{t['cpu_samples_per_s'] / 1e3:.0f} |")
    lines += ["", "Raw embreex traces the renderer's rays alone, in calls of 2048 rays on the "
              "same number of threads (each thread taking the next call). Wall-clock numbers "
              f"are the best of {ROUNDS} alternating runs of each; the CPU-time ratio (raw "
              "embreex's CPU seconds over the renderer's, same rays) and the samples per "
              "CPU-second depend less on other work sharing the machine. The second ceiling "
              "traces the same rays, in the same calls, with the queries the renderer's "
              "kernels make (bdpt.embree: Embree's rtcIntersect1 and rtcOccluded1 called "
              "from a kernel, as embreex's run() calls them from Cython); its ratio is the "
              "share of the renderer's time spent in Embree itself, as if Embree ran as fast "
              "among the renderer's kernels as alone. The k samples/s/core target is "
              "half of the 0.16 M samples/s/core the issue derives for kmax = 6 from 5-7 M "
              "Embree rays/s/thread.", "",
              "## Equal-time RMSE on glass_sphere: this BDPT against Mitsuba 3's path tracer",
              ""]
    if q is None:
        lines.append("Not measured in this run (`--throughput-only`).")
    elif q.get("mitsuba") is None:
        lines.append("Mitsuba 3 is not installed (`pip install mitsuba`): comparison skipped.")
    else:
        b, m = q["bdpt"], q["mitsuba"]
        lines += [
            f"{q['resolution']} pixels, kmax = {q['kmax']}, budget {q['budget_s']:.0f} s of "
            f"wall time each; master: BDPT with {q['master_spp']} spp "
            f"({q['master_seconds']:.0f} s).", "",
            "| renderer | spp | seconds | RMSE | RMSE at the budget |", "|---|---|---|---|---|",
            f"| bdpt (BDPT, mc sampler, balance heuristic) | {b['spp']} | {b['seconds']:.1f} | "
            f"{b['rmse']:.5f} | {b['rmse_at_budget']:.5f} |",
            f"| Mitsuba {m['version']} `{m['variant']}` path tracer | {m['spp']} | "
            f"{m['seconds']:.1f} | {m['rmse']:.5f} | {m['rmse_at_budget']:.5f} |", "",
            f"RMSE ratio bdpt / Mitsuba at equal time: **{q['rmse_ratio_bdpt_over_mitsuba']:.2f}**"
            " (target <= 1).", "",
            f"Consistency: Mitsuba with {m['long_spp']} spp has RMSE "
            f"{m['long_rmse_to_master']:.5f} to the BDPT master ({m['long_seconds']:.0f} s); "
            f"mean radiance Mitsuba {np.round(m['mean_radiance'], 4).tolist()}, BDPT "
            f"{np.round(q['bdpt_mean_radiance'], 4).tolist()}."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    p.add_argument("--throughput-only", action="store_true",
                   help="skip the Mitsuba comparison (minutes); the table goes to "
                        "render-throughput[-quick].md")
    args = p.parse_args(argv)
    threads = default_threads()
    if args.quick:
        sizes = dict(width=48, height=48, spp=8)
        qual = dict(width=32, height=32, master_spp=512, master_reps=8, budget=5.0)
    else:
        sizes = dict(width=128, height=128, spp=16)
        qual = dict(width=64, height=64, master_spp=4096, master_reps=16, budget=30.0)
    tp = [throughput("glass_sphere", **sizes, threads=threads)]
    if threads > 1:  # one core alone: no contention between the renderer's own threads
        tp.append(throughput("glass_sphere", **sizes, threads=1))
    if "office" in bdpt.scenes.NAMES:
        tp.append(throughput("office", **sizes, threads=threads))
    q = None if args.throughput_only else quality(**qual, threads=threads)
    text = report(tp, q, args.quick)
    stem = "render-throughput" if args.throughput_only else "render"
    write_text(result_path(stem, quick=args.quick), text)
    if q is not None:
        write_text(result_path(stem, "json", quick=args.quick),
                   json.dumps({"throughput": tp, "quality": q}, indent=1))
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
