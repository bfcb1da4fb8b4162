"""``bdpt.render``: bidirectional path tracing of a scene with a lowdisc sampler.

The render walks the W H spp samples in passes (pass j = sample j of every pixel), in
batches of consecutive samples. For each batch: the sampler's coordinates
(:mod:`bdpt.dimensions`); then, chunk by chunk on the render's threads and in one kernel
call a chunk (:mod:`bdpt.wavefront`), the eye and light subpaths depth by depth with one
Embree query per depth (:mod:`bdpt.subpaths`) and every connection strategy with one
occlusion query (:mod:`bdpt.connect`); and the accumulation into the film
(:mod:`bdpt.film`). Every random decision is a coordinate of the sampler,
and every kernel computes a path from its own coordinates alone, so the same seed and
settings give the same image bit for bit, whatever the thread count or batch size.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import queue
import time
from collections import namedtuple
from pathlib import Path

import numba
import numpy as np

import lowdisc

# lowdisc's memory check and the error it raises (OutputTooLargeError, which lowdisc's
# documentation promises users and bdpt's tests catch) are in no public module of
# lowdisc yet: taken from where they live rather than copied, so both packages refuse an
# oversized request alike
from lowdisc._validate import check_output_size

from . import embree
from ._jit import bind, compile_aside, compiled
from .adaptive import STOPPING_RULES, AdaptiveFilm, check_adaptive, look_levels, look_schedule
from .camera import Camera
from .connect import HEURISTICS, accumulate, connect, resolve, scratch_size, slot_count
from .dimensions import dims_needed
from .film import Film, save_image
from .geometry import Geometry, chunk_workers, default_threads, run_chunks
from .progress import Progress
from .scene import Scene, load_scene
from .subpaths import allocate, start, step
from .wavefront import callees, trace_chunk

__all__ = ["RenderResult", "render"]

_CHUNK = 1 << 10  # samples a thread takes at a time
# Without a batch_size, a batch takes as many samples as fit in _BATCH_BYTES, from
# _MIN_BATCH (chunks enough to even out two threads) to _MAX_BATCH: every batch ends with
# a thread waiting for the others' last (quarter) chunk, so fewer batches waste less (on
# two threads 32768 samples measured up to about 5 % faster than 8192; 65536 was slower
# on glass_sphere).
_BATCH_BYTES = 64 << 20
_MIN_BATCH = 8 * _CHUNK
_MAX_BATCH = 1 << 15

#: Storage for tracing a chunk of samples: their subpaths (:func:`bdpt.subpaths.allocate`),
#: the tracer's buffers for them (``_Tracer._chunk_buffers``), the connections' scratch
#: (:func:`bdpt.connect.scratch_size`) and the ray buffer of Embree's queries
#: (:func:`bdpt.embree.ray_buffer`).
_Store = namedtuple("_Store", ["E", "ER", "L", "LR", "pending", "shadow", "blocked", "rays",
                               "hits", "scratch", "rh"])


@dataclasses.dataclass
class RenderResult:
    """The outcome of :func:`render`.

    Attributes
    ----------
    image : numpy.ndarray
        (H, W, 3) float64 linear radiance, light-traced splats included.
    stderr : numpy.ndarray or None
        (H, W, 3) per-pixel standard error of ``image`` from the sampler's replications
        (None with fewer than two).
    spp : int
        Samples per pixel asked for; ``spp_done`` is how many the image holds (fewer only
        when the render was interrupted or reached its time limit).
    seed, sampler
        The seed and the sampler's name.
    rays : int
        Rays traced (closest-hit and shadow rays).
    seconds : float
        Wall time of the render.
    invalid : int
        NaN or infinite contributions, counted and left out of the image.
    settings : dict
        Everything the render used (resolution, kmax, light tracing, heuristic,
        strategies, sampler parameters, threads, batch size, dimensions, time limit).
    interrupted : bool
        Whether a KeyboardInterrupt ended the render early.
    time_limit_reached : bool
        Whether the render stopped at its ``time_limit`` before ``spp`` passes.
    sample_count : numpy.ndarray or None
        An adaptive render's (H, W) samples per pixel (None for a uniform render).
    relative_error : numpy.ndarray or None
        An adaptive render's (H, W) relative half-width of each pixel's interval at its
        last look (``inf`` where there was no look), at ``confidence``.
    adaptive : dict or None
        An adaptive render's summary: ``target_error``, ``confidence``, ``stopping``,
        ``min_spp``, ``max_spp``, ``samples`` (spent), ``uniform_samples`` (what a
        uniform render reaching the same worst pixel needs), ``converged`` (share of
        pixels that stopped below the target), ``rounds`` and ``looks`` (the replication
        counts at which pixels were looked at).
    """

    image: np.ndarray
    stderr: np.ndarray | None
    spp: int
    seed: object
    sampler: str
    rays: int
    seconds: float
    invalid: int
    settings: dict
    spp_done: int
    interrupted: bool = False
    time_limit_reached: bool = False
    sample_count: np.ndarray | None = None
    relative_error: np.ndarray | None = None
    adaptive: dict | None = None

    def save(self, path, *, exposure: float = 0.0) -> Path:
        """Write the image (format from the extension: .exr, .npy, .png); an EXR also
        holds the standard-error layer and the sample count (and, for an adaptive render,
        the per-pixel sample counts and relative errors as layers ``samples`` and
        ``error``)."""
        meta = {"bdpt_spp": int(self.spp_done), "bdpt_sampler": self.sampler,
                "bdpt_seed": str(self.seed)}
        layers = {}
        if self.sample_count is not None:
            layers = {"samples": self.sample_count, "error": self.relative_error}
        return save_image(path, self.image, stderr=self.stderr, exposure=exposure,
                          metadata=meta, layers=layers)

    def save_samples(self, path) -> Path:
        """Write an adaptive render's per-pixel sample counts: ``.npy`` (an (H, W) array)
        or ``.exr`` (one channel ``samples``); a ValueError for a uniform render."""
        if self.sample_count is None:
            raise ValueError("a uniform render has no per-pixel sample counts: every pixel "
                             f"took {self.spp_done}")
        counts = self.sample_count.astype(np.float64)
        if str(path).lower().endswith(".npy"):
            from lowdisc.files import write_npy

            return write_npy(Path(path), counts)
        return save_image(path, np.repeat(counts[..., None], 3, axis=2),
                          layers={"samples": counts})

    def save_stderr(self, path, *, exposure: float = 0.0) -> Path:
        """Write the standard-error image (a ValueError when there is none)."""
        if self.stderr is None:
            raise ValueError(f"sampler {self.sampler!r} gave {self.settings['replications']} "
                             f"replication(s) per pixel; a standard error needs at least 2")
        return save_image(path, self.stderr, exposure=exposure)


def _resolve_scene(scene) -> Scene:
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        from . import scenes

        if isinstance(scene, str) and scene in scenes.NAMES:
            return scenes.get(scene)
        if Path(scene).is_file():
            return load_scene(scene)
        shown = ", ".join(repr(n) for n in scenes.NAMES)
        raise ValueError(f"scene {str(scene)!r} is neither a scene file nor a built-in scene "
                         f"({shown})")
    raise TypeError(f"scene must be a bdpt.Scene, a scene file or a built-in scene name; got "
                    f"{type(scene).__name__}")


def _positive(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer; got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be at least 1; got {value}")
    return int(value)


def _time_limit(value, name: str = "time_limit") -> float | None:
    """``value`` as seconds, a positive finite number, or None (no limit)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number of seconds or None (no limit); got "
                        f"{value!r}")
    seconds = float(value)
    if not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"{name} must be a positive, finite number of seconds; got "
                         f"{value!r}")
    return seconds


def _check_memory(width: int, height: int, spp: int, kmax: int, batch: int, threads: int,
                  chunk: int = _CHUNK) -> None:
    """Fail before allocating when the film or the path storage of a render would not fit
    (OutputTooLargeError, a ValueError): a huge width or kmax is a clear error, not an
    attempt to allocate terabytes."""
    check_output_size(height, width, 3, itemsize=4 * 8, what="film (four float64 images)",
                      hint="render fewer pixels (width, height)")
    n = min(batch, width * height * spp)
    c = min(chunk, n)
    # a chunk in flight holds an eye subpath of kmax + 1 vertices, a light subpath of kmax
    # and the buffers for its rays, and its thread the connections' scratch
    chunk_bytes = chunk_workers(n, threads, c) * (
        c * _chunk_sample_bytes(kmax + 1, kmax, slot_count(kmax)) + _store_fixed_bytes(kmax))
    check_output_size(n * _batch_bytes(kmax) + chunk_bytes, itemsize=1,
                      what="path storage (bytes)",
                      hint=f"lower kmax (here {kmax}) or batch_size (here {n})")


def _store_fixed_bytes(kmax: int) -> int:
    """Bytes of a chunk's storage that do not grow with the chunk: the connections'
    scratch and the ray buffer of Embree's queries."""
    return 8 * scratch_size(kmax) + embree.RAY_BUFFER_BYTES


def _batch_bytes(kmax: int) -> int:
    """Bytes a sample of a batch holds: what it adds to the film (its own pixel's sum and
    kmax splats) and its sampler coordinates, twice (the batch traced and the one before
    or after)."""
    return _batch_sample_bytes(kmax) + 2 * 8 * dims_needed(kmax)


def _default_batch(kmax: int) -> int:
    """Samples a batch when ``batch_size`` is not given: a whole number of chunks, as many
    as fit in ``_BATCH_BYTES``, within ``_MIN_BATCH .. _MAX_BATCH``."""
    fit = _BATCH_BYTES // _batch_bytes(kmax) // _CHUNK * _CHUNK
    return max(_MIN_BATCH, min(_MAX_BATCH, fit))


def _leaves(tree):
    """The arrays of a nest of dicts, lists and tuples (anything else is skipped)."""
    if isinstance(tree, np.ndarray):
        yield tree
    elif isinstance(tree, (dict, list, tuple)):
        for item in (tree.values() if isinstance(tree, dict) else tree):
            yield from _leaves(item)


def _linear_bytes(arrays_for, k: int) -> int:
    """Bytes of the arrays ``arrays_for(k)`` makes, for storage linear in ``k``: sized from
    ``k`` = 1 and 2, so that a huge kmax is priced without being allocated."""
    one, two = (sum(a.nbytes for a in _leaves(arrays_for(v))) for v in (1, 2))
    return one + (k - 1) * (two - one)


def _batch_sample_bytes(kmax: int) -> int:
    """Bytes one sample of a batch holds in a tracer (``_Tracer._batch_buffers``)."""
    return _linear_bytes(lambda k: _Tracer._batch_buffers(1, k), kmax)


def _chunk_sample_bytes(eye_vertices: int, light_vertices: int, slots: int) -> int:
    """Bytes one sample of a chunk in flight holds in a tracer: its eye and light subpaths
    (:func:`~bdpt.subpaths.allocate`) and its buffers (``_Tracer._chunk_buffers``)."""
    return (_linear_bytes(lambda v: allocate(1, v), eye_vertices)
            + _linear_bytes(lambda v: allocate(1, v), light_vertices)
            + _linear_bytes(lambda s: _Tracer._chunk_buffers(1, s), slots))


def enabled_strategies(kmax: int, light_tracing: bool, strategies=None) -> np.ndarray:
    """Boolean (kmax + 2, kmax + 2) table of the strategies (s, t) a render uses."""
    on = np.zeros((kmax + 2, kmax + 2), np.bool_)
    for k in range(1, kmax + 1):
        for s in range(k + 1):
            t = k + 1 - s
            on[s, t] = light_tracing or t != 1
    if strategies is not None:
        wanted = np.zeros_like(on)
        if isinstance(strategies, (str, bytes, dict)) or not hasattr(strategies, "__iter__"):
            raise TypeError(f"strategies must be an iterable of pairs (s, t); got "
                            f"{strategies!r}")
        for st in strategies:
            if isinstance(st, (str, bytes)) or not hasattr(st, "__len__") or len(st) != 2 \
                    or not all(isinstance(x, (int, np.integer))
                               and not isinstance(x, (bool, np.bool_)) for x in st):
                raise TypeError(f"strategies must be pairs (s, t) of integers; got {st!r}")
            s, t = (int(x) for x in st)
            if not (0 <= s <= kmax and 1 <= t <= kmax + 1 and 1 <= s + t - 1 <= kmax):
                raise ValueError(f"strategy (s, t) = ({s}, {t}) does not exist for kmax = "
                                 f"{kmax}: it needs t >= 1 and 1 <= s + t - 1 <= kmax")
            wanted[s, t] = True
        on &= wanted
        if not on.any():
            raise ValueError(f"strategies must name at least one strategy the render uses; "
                             f"got {strategies!r}")
    return on


def render(scene, *, sampler="mc", spp: int | None = None, seed=0, width=None, height=None,
           kmax=None, light_tracing=None, heuristic: str = "balance", progress: bool = False,
           strategies=None, threads: int | None = None, batch_size: int | None = None,
           time_limit: float | None = None, target_error: float | None = None,
           max_spp: int | None = None, min_spp: int | None = None, confidence: float = 0.95,
           stopping: str = "interval", **sampler_params) -> RenderResult:
    """Render ``scene`` by bidirectional path tracing.

    Parameters
    ----------
    scene : Scene, str or path
        A scene, a scene file or the name of a built-in scene (:data:`bdpt.scenes.NAMES`).
    sampler : str or lowdisc.samplers.Sampler
        A name from :data:`lowdisc.samplers.NAMES` (built with ``spp``, ``seed`` and
        ``**sampler_params``, e.g. ``sampler="rqmc-padded", m=16``) or a built sampler.
    spp : int
        Samples per pixel, >= 1 (default 16, or a built sampler's own).
    seed : None, int, SeedSequence or Generator
        The sampler's seed.
    width, height, kmax, light_tracing
        Override the scene's own settings (``kmax`` counts edges, >= 1; ``light_tracing``
        switches the t = 1 strategies).
    heuristic : {"balance", "power", "none"}
        MIS weights; "none" leaves contributions unweighted and is meant for single
        strategies (``strategies=[(s, t)]``).
    progress : bool
        Report progress on standard error (:class:`bdpt.progress.Progress`): a bar when
        standard error is a terminal, otherwise a plain line at the start, at most every
        10 s and at the end. False reports nothing.
    strategies : iterable of (s, t), optional
        Use only these strategies (the MIS weights are then over these alone).
    threads : int, optional
        Threads for the kernels and Embree (default: the usable cores, at most 8). The
        image does not depend on it.
    batch_size : int, optional
        Samples traced together (memory grows with it; the image does not depend on it).
        Default: as many as fit in 64 MiB of batch storage (what each sample adds to
        the film, and its sampler coordinates), from 8192 to 32768.
    time_limit : float, optional
        Seconds of wall time, counted from the call (loading the scene and, on a first
        call, compiling the kernels included), after which the render stops as Ctrl-C
        stops it: the time is looked at after each batch, and the image keeps the passes
        complete by then, with ``time_limit_reached=True``. It always finishes its first
        pass, however late, so there is an image. None (the default): no limit.
    target_error : float, optional
        Render adaptively (:mod:`bdpt.adaptive`): sample each pixel, a replication of the
        sampler at a time, until the half-width of its interval at ``confidence`` is at
        most this share of its value (luminance; 0.05 for 5 %), or ``max_spp``. Needs a
        sampler with replications (``m`` below the budget, or ``mc``).
    max_spp, min_spp : int, optional
        An adaptive render's budget per pixel (default ``spp``, or 256) and the samples
        every pixel takes before its first look (default four replications, at most
        ``max_spp``); multiples of the replication size ``m``.
    confidence : float
        The confidence of an adaptive render's intervals, valid over all its looks
        (default 0.95).
    stopping : {"interval", "half-buffer"}
        An adaptive render's stopping rule: the confidence interval (default), or the
        half-buffer heuristic of Blender Cycles with ``target_error`` as its threshold,
        a baseline that states no confidence (see :mod:`bdpt.adaptive`).

    Returns
    -------
    RenderResult

    Notes
    -----
    Ctrl-C (KeyboardInterrupt) stops the render after the last complete pass and returns
    what is done, with ``spp_done`` samples per pixel and ``interrupted=True``. A time
    limit stops it the same way: only whole passes enter the image (every pixel has the
    same sample count), so the result is exactly the image of ``spp=spp_done``. It runs
    over the limit by at most the batch being traced when the limit passes (and by the
    whole first pass if that takes longer); a smaller ``batch_size`` stops it sooner.

    Examples
    --------
    >>> import bdpt
    >>> r = bdpt.render("furnace", spp=4, width=4, height=4, kmax=2, seed=1)
    >>> r.image.shape, r.spp_done, r.sampler, r.invalid
    ((4, 4, 3), 4, 'mc', 0)
    """
    t0 = time.perf_counter()
    scene = _resolve_scene(scene)
    scene.validate()
    cam_doc = scene.camera
    settings_doc = scene.render_settings
    width = cam_doc["width"] if width is None else _positive(width, "width")
    height = cam_doc["height"] if height is None else _positive(height, "height")
    kmax = settings_doc["kmax"] if kmax is None else _positive(kmax, "kmax")
    if not isinstance(progress, (bool, np.bool_)):
        raise TypeError(f"progress must be True or False; got {progress!r}")
    if light_tracing is None:
        light_tracing = settings_doc["light_tracing"]
    elif not isinstance(light_tracing, (bool, np.bool_)):
        raise TypeError(f"light_tracing must be True or False; got {light_tracing!r}")
    if not isinstance(heuristic, str) or heuristic not in HEURISTICS:
        shown = ", ".join(repr(h) for h in HEURISTICS)
        raise ValueError(f"{heuristic!r} is not a valid heuristic. It must be one of {{{shown}}}")
    threads = default_threads() if threads is None else _positive(threads, "threads")
    time_limit = _time_limit(time_limit)
    deadline = None if time_limit is None else t0 + time_limit
    batch = _default_batch(kmax) if batch_size is None else _positive(batch_size, "batch_size")

    adaptive = target_error is not None
    if not adaptive and (max_spp is not None or min_spp is not None
                         or stopping != "interval"):
        raise ValueError("max_spp, min_spp and stopping set an adaptive render: pass "
                         "target_error too, or spp for a uniform render")
    if adaptive:
        spp = _budget(spp, max_spp)
    if isinstance(sampler, str):
        spp = 16 if spp is None else _positive(spp, "spp")
        smp = lowdisc.samplers.get(sampler, spp=spp, seed=seed, image=(width, height),
                                   **sampler_params)
    elif hasattr(sampler, "samples") and hasattr(sampler, "replication_of"):
        if sampler_params:
            raise TypeError("sampler parameters go with a sampler name, not a built sampler")
        if spp is not None and _positive(spp, "spp") != sampler.spp:
            raise ValueError(f"spp={spp} differs from the given sampler's spp={sampler.spp}")
        smp = sampler
        spp = smp.spp
    else:
        raise TypeError(f"sampler must be a name from lowdisc.samplers.NAMES or a sampler; "
                        f"got {sampler!r}")
    if adaptive:
        if stopping not in STOPPING_RULES:
            raise ValueError(f"stopping must be one of {', '.join(map(repr, STOPPING_RULES))}"
                             f"; got {stopping!r}")
        plan = _adaptive_plan(smp, target_error, confidence, min_spp) + (stopping,)
    _check_memory(width, height, spp, kmax, batch, threads)
    on = enabled_strategies(kmax, bool(light_tracing), strategies)

    geo = Geometry(scene, threads=threads)
    cam = Camera.from_dict(cam_doc, width=width, height=height)
    tracer = _Tracer(geo, cam, smp, kmax, on, HEURISTICS.index(heuristic), threads,
                     min(batch, width * height * spp))
    tracer.compile_aside()  # on a cold cache; the camera's check compiles meanwhile
    geo.check_camera(cam_doc)
    settings = {
        "scene": scene.name, "width": width, "height": height, "kmax": kmax,
        "light_tracing": bool(light_tracing), "heuristic": heuristic,
        "strategies": None if strategies is None else sorted(
            (int(s), int(t)) for s, t in zip(*np.nonzero(on), strict=True)),
        "sampler": smp.name, "sampler_params": dict(sampler_params),
        "replications": int(smp.replications), "threads": threads,
        "batch_size": tracer.batch, "dims": tracer.dims, "time_limit": time_limit,
    }
    if adaptive:
        return _render_adaptive(tracer, plan, width, height, smp, seed, settings, progress,
                                f"bdpt {scene.name}", t0, deadline)
    film = Film(width, height, smp.replication_of(np.arange(spp, dtype=np.int64)))

    P = width * height
    total = P * spp
    interrupted = out_of_time = False
    pending = []  # a traced batch not yet in the film: (batch, first, last, passes done)

    def settle():
        # batches enter the film one after the other, each after the one before, as the
        # image of a pass a batch leaves unfinished is where the next one starts from
        if pending:
            done, first, last, complete = pending.pop()
            buf = film.buffers(first, last)
            tracer.accumulate(done, first, buf)
            film.commit(buf, first, complete)

    with Progress(total, f"bdpt {scene.name}", "sample", enabled=progress) as bar:
        try:
            for a in range(0, total, tracer.batch):
                b = min(total, a + tracer.batch)
                after = np.arange(b, min(total, b + tracer.batch), dtype=np.int64)
                # the batch before enters the film on this thread while the others trace
                done = tracer.trace(np.arange(a, b, dtype=np.int64), P,
                                    after if after.size else None, before=settle)
                pending.append((done, a // P, (b - 1) // P, b // P))
                bar.update(b - a)
                # out of time, once the first pass is complete (so there is an image):
                # stop as Ctrl-C does, keeping the whole passes traced so far
                if deadline is not None and P <= b < total and time.perf_counter() >= deadline:
                    out_of_time = True
                    break
            settle()
        except KeyboardInterrupt:
            interrupted = True
            settle()  # a batch fully traced still counts

    return RenderResult(
        image=film.image(), stderr=film.stderr(), spp=spp, seed=seed, sampler=smp.name,
        rays=tracer.rays, seconds=time.perf_counter() - t0, invalid=tracer.invalid,
        settings=settings, spp_done=film.passes_done, interrupted=interrupted,
        time_limit_reached=out_of_time)


def _budget(spp, max_spp) -> int:
    """An adaptive render's samples per pixel at most: ``max_spp`` (``spp`` its synonym)."""
    if spp is not None and max_spp is not None and _positive(spp, "spp") != _positive(
            max_spp, "max_spp"):
        raise ValueError(f"an adaptive render's budget is max_spp (spp is its synonym); got "
                         f"spp={spp} and max_spp={max_spp}")
    return _positive(max_spp if max_spp is not None else spp if spp is not None else 256,
                     "max_spp")


def _with_replications() -> str:
    from lowdisc import samplers

    return ", ".join(n for n in samplers.NAMES
                     if n == "mc" or "m" in samplers.parameters(n))


def _adaptive_plan(smp, target_error, confidence, min_spp):
    """``(target, alpha, m, min_reps, max_reps)`` of an adaptive render with sampler
    ``smp`` (built with the budget as its spp)."""
    if smp.replications < 2:
        raise ValueError(
            f"an adaptive render (target_error) needs a sampler with at least two "
            f"replications in max_spp={smp.spp} samples, for an error estimate; sampler "
            f"{smp.name!r} has {smp.replications}. Samplers with replications: "
            f"{_with_replications()} (with m below max_spp, e.g. m=16)")
    m = smp.spp // smp.replications
    if min_spp is None:
        min_spp = min(4 * m, smp.spp)
    else:
        min_spp = _positive(min_spp, "min_spp")
    target, conf, min_reps, max_reps = check_adaptive(target_error, confidence, min_spp,
                                                      smp.spp, m)
    return target, 1.0 - conf, m, min_reps, max_reps


def _render_adaptive(tracer, plan, width, height, smp, seed, settings, progress, label,
                     t0, deadline) -> RenderResult:
    """Rounds of one replication over the pixels still active (:mod:`bdpt.adaptive`);
    a round interrupted or cut by the time limit is left out, as a pass is."""
    target, alpha, m, min_reps, max_reps, stopping = plan
    P = width * height
    film = AdaptiveFilm(width, height, m)
    looks = look_schedule(min_reps, max_reps)
    levels = dict(zip(looks, look_levels(looks, alpha), strict=True))
    interrupted = out_of_time = False
    with Progress(P * smp.spp, label, "sample", enabled=progress) as bar:
        try:
            for k in range(max_reps):
                active = np.flatnonzero(film.active)
                if active.size == 0:
                    break
                own, splat = np.zeros((P, 3)), np.zeros((P, 3))
                # pass-major ids of replication k's samples of the active pixels
                ids = (np.arange(k * m, (k + 1) * m, dtype=np.int64)[:, None] * P
                       + active[None, :]).reshape(-1)
                for a in range(0, ids.size, tracer.batch):
                    part = ids[a:a + tracer.batch]
                    o, sp, to, pixel, _ = tracer.trace(part, P)
                    # in the order of the samples, then of their splats: the same sums
                    # whatever the batch size or thread count
                    np.add.at(own, pixel, o)
                    hit = to >= 0
                    np.add.at(splat, to[hit], sp[hit])
                    bar.update(part.size)
                film.commit(active, own, splat)
                if k + 1 in levels and stopping == "interval":
                    film.look(levels[k + 1], target)  # the rate spent at this look
                elif k + 1 in levels:
                    film.look_half_buffer(target)
                if deadline is not None and time.perf_counter() >= deadline:
                    out_of_time = k + 1 < max_reps and film.active.any()
                    break
        except KeyboardInterrupt:
            interrupted = True
    counts = film.sample_count()
    settings = {**settings, "target_error": target, "confidence": 1.0 - alpha,
                "min_spp": min_reps * m, "max_spp": max_reps * m, "stopping": stopping}
    summary = {"target_error": target, "confidence": 1.0 - alpha, "stopping": stopping,
               "min_spp": min_reps * m, "max_spp": max_reps * m, "samples": int(counts.sum()),
               "uniform_samples": film.uniform_samples() if film.rounds >= 2 else None,
               "converged": float(np.mean(film.error <= target)), "rounds": film.rounds,
               "looks": looks}
    return RenderResult(
        image=film.image(), stderr=film.stderr() if film.rounds >= 2 else None,
        spp=smp.spp, seed=seed, sampler=smp.name, rays=tracer.rays,
        seconds=time.perf_counter() - t0, invalid=tracer.invalid, settings=settings,
        spp_done=int(counts.max()), interrupted=interrupted, time_limit_reached=out_of_time,
        sample_count=counts, relative_error=film.error.reshape(height, width),
        adaptive=summary)


class _Tracer:
    """The per-batch pipeline, with storage allocated once per render.

    A batch is cut into chunks of ``chunk`` consecutive samples, and each thread takes
    the next chunk when done with one: a chunk's subpaths are walked depth by depth (one
    Embree query per depth for its eye and light rays), then connected (one occlusion
    query) and resolved into what each sample adds to the film, all on one thread and in
    one kernel call (:func:`~bdpt.wavefront.trace_chunk`), and no thread waits for the
    other between depths. The subpaths, shadow rays (with what each decides), ray
    buffers, Embree's answers and the connections' scratch a chunk needs are a chunk's
    worth of storage taken from a pool, one set per thread: they stay in that core's
    caches, and do not grow with the batch, which holds only each sample's sum for its
    own pixel and its splats (and the sampler's coordinates). Every ray buffer is written
    in float32 by the kernels themselves. The calling thread also computes the sampler's
    coordinates of the next batch and adds the batch before to the film (serially, so
    that contributions are added in the same order whatever the thread count) while the
    other threads trace: the batches' results alternate between two sets of storage.
    """

    #: Drive a chunk's steps from Python instead, each Embree query through
    #: :meth:`Geometry.trace_hits <bdpt.geometry.Geometry.trace_hits>` and
    #: :meth:`~bdpt.geometry.Geometry.trace_occluded`: the same image bit for bit, the
    #: reference the one-call chunks are tested against, and how the renderer's benchmark
    #: records its rays.
    stepwise = False

    def __init__(self, geo, cam, sampler, kmax, enabled, heuristic, threads, batch,
                 chunk=_CHUNK):
        self.geo, self.cam, self.sampler = geo, cam, sampler
        self.G = geo.arrays
        self.kmax = kmax
        self.enabled = enabled
        self.heuristic = heuristic
        self.threads = threads
        self.batch = batch
        self.chunk = min(chunk, batch)
        self.dims = dims_needed(kmax)
        ts, ss = np.nonzero(enabled.T)  # (t, s) pairs of enabled strategies
        self.max_eye = int(ts.max())
        self.max_light = int(ss.max())
        self.slots = slot_count(kmax)
        self.results = self._batch_buffers(batch, kmax)
        self._turn = 0
        # one chunk's storage per thread run_chunks traces a batch on, so taking a set
        # never waits
        self.stores = [self._store(self.chunk)
                       for _ in range(chunk_workers(batch, threads, self.chunk))]
        self._free = queue.SimpleQueue()
        for store in self.stores:
            self._free.put(store)
        self.rays = 0
        self.invalid = 0
        self._ahead = None  # (ids, pixels, indices, coordinates) of the next batch
        self._entries = {}  # kernel -> its compiled function for the tracer's arguments
        self._aside = None  # the connections compiling in a child process

    @staticmethod
    def _batch_buffers(batch, kmax):
        """A batch's storage for ``batch`` samples: what :func:`~bdpt.connect.resolve`
        leaves of each (its own pixel's sum, its kmax splats and their pixels) and its
        count of invalid contributions."""
        # two sets: one being traced, one (the batch before) being added to the film
        return [(np.zeros((batch, 3)), np.zeros((batch, kmax, 3)),
                 np.zeros((batch, kmax), np.int32), np.zeros(batch, np.int32))
                for _ in range(2)]

    @staticmethod
    def _chunk_buffers(chunk, S):
        """A chunk's buffers besides its subpaths, for ``chunk`` samples of ``S`` slots."""
        return {
            # up to one shadow ray a slot, with what it decides (connect.resolve), and one
            # eye and one light ray a sample
            "pending": (np.zeros(chunk * S, np.int32), np.zeros(chunk * S, np.int32),
                        np.zeros((chunk * S, 3))),
            "shadow": (np.zeros((chunk * S, 3), np.float32),
                       np.zeros((chunk * S, 3), np.float32), np.zeros(chunk * S, np.float32)),
            "blocked": np.zeros(chunk * S, np.int32),  # Embree's answer for each
            "rays": (np.zeros(2 * chunk, np.int64), np.zeros((2 * chunk, 3), np.float32),
                     np.zeros((2 * chunk, 3), np.float32), np.zeros(2 * chunk, np.float32)),
            # Embree's closest hits of those rays: triangle and barycentrics
            "hits": (np.zeros(2 * chunk, np.int32), np.zeros(2 * chunk, np.float32),
                     np.zeros(2 * chunk, np.float32)),
        }

    def _store(self, n):
        """Storage for tracing ``n`` samples at once: their subpaths and buffers."""
        E, ER = allocate(n, self.max_eye)
        L, LR = allocate(n, max(self.max_light, 1))
        return _Store(E, ER, L, LR, **self._chunk_buffers(n, self.slots),
                      scratch=np.zeros(scratch_size(self.kmax)), rh=embree.ray_buffer())

    def trace(self, ids, P, next_ids=None, before=None):
        """Trace samples ``ids`` (pass-major: pixel = id % P, pass = id // P); returns
        what :meth:`accumulate` adds to the film, valid until the call after next.

        Meanwhile the calling thread calls ``before()`` if given, then computes the
        sampler's coordinates of ``next_ids``, the next batch, if given.
        """
        n = ids.size
        ahead, self._ahead = self._ahead, None
        if ahead is None or not np.array_equal(ahead[0], ids):  # the first batch
            ahead = self._batch(ids, P) if self._entries else self._compile(ids, P)
        _, pixel, index, u = ahead
        own, splat, splat_to, bad = (a[:n] for a in self.results[self._turn])
        self._turn ^= 1

        def part(lo, hi):
            # the chunk's rows of the batch arrays, traced in a store of its own
            store = self._free.get()
            try:
                if self.stepwise:
                    return (self._walk(store, pixel[lo:hi], u[lo:hi])
                            + self._connect(store, hi - lo, own[lo:hi], splat[lo:hi],
                                            splat_to[lo:hi], bad[lo:hi]))
                return self._bound(trace_chunk, *self._chunk_args(
                    store, pixel[lo:hi], u[lo:hi], own[lo:hi], splat[lo:hi], splat_to[lo:hi],
                    bad[lo:hi]))
            finally:
                self._free.put(store)

        def first():
            if before is not None:
                before()
            if next_ids is not None:
                self._ahead = self._batch(next_ids, P)

        self.rays += sum(run_chunks(part, n, self.threads, self.chunk, first=first))
        self.invalid += int(bad.sum())
        return own, splat, splat_to, pixel, index

    def _chunk_args(self, store, pixel, u, own, splat, splat_to, bad):
        """:func:`~bdpt.wavefront.trace_chunk`'s arguments for tracing the samples
        ``pixel, u`` in ``store``, into the batch's rows ``own, splat, splat_to, bad``."""
        return (self.G, self.geo.embree_handle, self.cam.array, self.kmax, self.enabled,
                self.heuristic, pixel, u, pixel.size, store.E, store.ER, store.L, store.LR,
                self.max_eye, self.max_light, store.rays, store.hits, store.shadow,
                store.pending, store.blocked, store.scratch, store.rh, own, splat, splat_to,
                bad)

    def compile_aside(self):
        """Start compiling the chunk kernel's connections and first depth, about half of
        a cold compile, in a child process (:func:`bdpt._jit.compile_aside`; nothing if
        they are compiled or cached): the render calls it as soon as the tracer is built,
        so that the camera's check, the sampler and the subpaths' depths compile here
        meanwhile, and the first batch (:meth:`_compile`) waits for it."""
        if self.stepwise or self._aside is not None:
            return
        n = self.chunk
        rows = [a[:n] for a in self.results[0]]  # own, splat, splat_to, bad
        # stand-ins of the types of the coordinates, which are not computed yet
        coords = (np.zeros(n, np.int64), np.zeros((n, self.dims)))
        calls = callees(*self._chunk_args(self.stores[0], *coords, *rows))
        self._aside = compile_aside([calls["connect"], calls["start"]])

    def _compile(self, ids, P):
        """:meth:`_batch` of the first batch, with the chunk kernel's callees compiled in
        parallel where nothing is yet: the connections and first depth in a child
        process (:meth:`compile_aside`), while this one computes the batch's coordinates
        (compiling the sampler's kernels) and compiles the later depths'; the chunk
        kernel's own compile then finds them all compiled or cached."""
        self.compile_aside()
        aside, self._aside = self._aside, None
        try:
            ahead = self._batch(ids, P)
            n = min(self.chunk, ids.size)
            args = self._chunk_args(self.stores[0], ahead[1][:n], ahead[3][:n],
                                    *(a[:n] for a in self.results[0]))
            if aside is not None and not compiled(trace_chunk, *args):
                kernel, extend_args = callees(*args)["extend"]
                bind(kernel, *extend_args)
        finally:
            if aside is not None:
                aside.join()
        return ahead

    def _batch(self, ids, P):
        """``(ids, pixel, index, u)`` of samples ``ids``: their pixels and pass numbers
        (one divmod) and the sampler's coordinates."""
        index, pixel = np.divmod(ids, P)
        return ids, pixel, index, self._samples(pixel, index)

    @staticmethod
    def accumulate(done, first_pass, buf):
        """Add a batch :meth:`trace` returned to the pass images ``buf`` (passes from
        ``first_pass`` on)."""
        own, splat, splat_to, pixel, index = done
        accumulate(own, splat, splat_to, pixel, first_pass, index, buf)

    def walk(self, pixel, index):
        """The eye and light subpaths of samples (pixel, index), depth by depth, in
        storage of their own (one chunk of them all, on this thread)."""
        u = self._samples(pixel, index)
        store = self._store(pixel.size)
        self.rays += self._walk(store, pixel, u)
        return store.E, store.L

    def _samples(self, pixel, index):
        """The sampler's coordinates, computed on the calling thread alone: as a parallel
        kernel its idle threads would spin, taking a core from the render's own threads,
        while it can instead overlap the walks of the batch before (:meth:`trace`). Only
        ever the calling thread: Numba's workqueue threading layer aborts the process when
        parallel kernels run on two threads at once."""
        before = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            return np.ascontiguousarray(self.sampler.samples(pixel, index, self.dims))
        finally:
            numba.set_num_threads(before)

    def _bound(self, kernel, *args):
        """Call ``kernel`` through the compiled function for these argument types, bound
        on its first call (:func:`bdpt._jit.bind`): every later call of the tracer passes
        the same types, as its arguments are its own stores, slices of its own
        contiguous arrays, Embree's answers and Python ints."""
        entry = self._entries.get(kernel)
        if entry is None:
            entry = self._entries[kernel] = bind(kernel, *args)
        return entry(*args)

    def _walk(self, store, pixel, u):
        """The subpaths of ``pixel.size`` samples, from their first vertices to their
        last, in the first rows of ``store`` (the kernels touch no other); returns the
        number of rays traced."""
        G, cam, me, ml = self.G, self.cam.array, self.max_eye, self.max_light
        n = pixel.size
        E, ER, L, LR = store.E, store.ER, store.L, store.LR
        rows, o32, d32, tf32 = store.rays  # up to one eye and one light ray a path
        ne, m = self._bound(start, G, cam, pixel, u, E, ER, L, LR, me, ml, 0, n, rows, o32,
                            d32, tf32)
        rays = 0
        while m:
            rays += m
            tfar, prim, bu, bv = self.geo.trace_hits(o32[:m], d32[:m], tf32[:m])
            ne, m = self._bound(step, G, cam, u, rows, tfar, prim, bu, bv, ne, m, E, ER, L, LR,
                                me, ml, o32, d32, tf32)
        return rays

    def _connect(self, store, n, own, splat, splat_to, bad):
        """Every strategy of the ``n`` samples walked in ``store`` and their shadow rays,
        then what each sample adds to the film (:func:`~bdpt.connect.resolve`); returns
        the number of rays traced."""
        o32, d32, t32 = store.shadow  # up to one shadow ray a slot
        m = self._bound(connect, self.G, self.cam.array, self.kmax, self.enabled,
                        self.heuristic, store.E, store.L, 0, n, own, splat, splat_to, o32,
                        d32, t32, store.pending, bad, store.scratch)
        if m:
            occluded = self.geo.trace_occluded(o32[:m], d32[:m], t32[:m])
            self._bound(resolve, occluded, store.pending, m, own, splat_to)
        return m
