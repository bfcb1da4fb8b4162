"""The one jit decorator every bdpt kernel is compiled with.

The same options as lowdisc's (bdpt may not import lowdisc's private modules): kernels
are cached on disk, use NumPy's error model (no Python exceptions from inside loops:
inputs are validated before a kernel is called) and release the GIL, so the renderer
runs one kernel on two halves of a batch from two Python threads.

Numba checks a cached kernel against its own source file only, while a kernel's compiled
code holds every kernel it calls, from other modules too: the renderer's one-call chunk
(:func:`bdpt.wavefront.trace_chunk`) holds nearly all of them. So a bdpt kernel's cache
is also stamped with a digest of all of bdpt's modules (:class:`_PackageStampLocator`),
and an edit to any of them compiles the kernels again rather than running stale code.

What a cold compile costs
-------------------------
Measured on the first render of ``glass_sphere`` with an empty cache (about 34 s of CPU
before the rules below, 2 cores; per-function times from Numba's compile events). Numba
compiles every kernel a kernel calls as a function of its own, then links its LLVM
module into the caller's and optimises and compiles the whole again, so code is
optimised once per level of calls above it:

- **Numba's own work, not LLVM's, is most of it** (about 60 %: typing, lowering, building
  the IR text in Python). Compile time against the lines of LLVM IR a kernel's module
  holds (wall times on a busy machine, LLVM's share in brackets): ``_vec.scale`` 181
  lines 0.37 s (0.07), ``cos_sin_2pi`` 234 lines 0.34 s (0.07), ``connect._join`` 827
  lines 1.20 s (0.16), ``connect._vertex_rows`` 1,660 lines 4.4 s (0.9). And it grows
  faster than the size of a function: with :mod:`bdpt.connect`'s helpers inlined into
  the connections (``inline="always"``) the render's compile took 28-29 s of CPU against
  24 s with them apart, and with the subpaths and connections inlined into the chunk
  kernel as well 29 s, 21 s of it the chunk kernel's (runs one after the other, not side
  by side). Large kernels stay functions of their own.
- **Every kernel Python may call gets a CPython wrapper** that unboxes its arguments, and
  for a namedtuple of arrays that is most of its code: :func:`~bdpt.subpaths.extend`'s
  LLVM module was 3,371 lines with it and 1,583 without, ``connect._vertex_rows``' 1,660
  and 507, :func:`~bdpt.camera.camera_project`'s 630 and 99. A helper only kernels call
  is compiled with ``python=False`` (no CPython or cfunc wrapper); the kernels the chunk
  kernel calls that Python calls too (the stepwise tracer, tests) have a thin entry
  point for Python (``start`` calls ``_start``), compiled only when Python calls it.
- **Each distinct argument type tuple is a compile of its own, and a literal is its own
  type**: ``extend(..., True, ..., 0, ...)`` and ``extend(..., False, ..., ne, ...)``
  compiled ``extend`` twice (4.1 and 3.5 s), and likewise ``_vertex_rows``, ``_pack``,
  ``_side_sums``, ``bsdf_sample``, the dimension pairs (one compile per literal depth). A
  kernel passes constants to another as ``np.int64(0)`` / ``np.bool_(True)``, typed
  as their types rather than their values.
- **Numba's fixed cost per function** is about 0.1 s of CPU (a three-line tuple helper
  cost 0.07-0.15 s), so the helpers of a few lines (:mod:`bdpt._vec`, the dimension
  pairs, the camera's and lights' one-liners) are ``inline="always"``: typed in their
  callers, never compiled alone. A small kernel whose only job is to call others
  (:func:`~bdpt.subpaths.step`, ``connect._mis_sums``) is inlined too: compiled apart,
  its module would be a copy of its callees', optimised and compiled once more.

Together these cut the first render's CPU time (imports and the sampler's compile
included) to 0.63-0.68 of what it was: run side by side with the code before them on a
loaded machine, glass_sphere 49.6 -> 31.0 s and office 62.9 -> 42.6 s (before them it
took 34 s on a quieter one). Of what is left, in Numba's compile events: the connections
(``_connect`` and its helpers) about 44 %, :func:`~bdpt.subpaths.extend` 14 %, the chunk
kernel's own optimisation of everything linked into it 13-15 %, ``_start`` 6-8 %. Tried
and not kept: ``_start`` inlined into the chunk kernel (what it saved, the chunk kernel
then spent); the helpers' index arithmetic precomputed as module constants (typing one
binary operation of two literals is slow, but ``_join`` compiled only 5-15 % faster).

Compiling on two cores
----------------------
Numba compiles one function at a time in a process, so the rules above shorten a cold
compile but leave it serial. :func:`compile_aside` hands part of it to a forked child
process, which compiles into the on-disk cache while this process compiles the rest;
kernels that call what the child compiled then load it from the cache (with its LLVM
bitcode, for linking). The render gives the child the connections and the first depth
(``_connect``, ``_start``: about half of the compile) as soon as its tracer is built
(:func:`bdpt.wavefront.callees` says what the chunk kernel passes them), and meanwhile
checks the camera, computes the first batch's coordinates (compiling the sampler) and
compiles :func:`~bdpt.subpaths.extend`; the chunk kernel's own compile, which links and
optimises everything again, stays serial. Measured as pairs of cold first renders
(``bdpt.render`` of 16 x 16 pixels, fresh processes, empty caches, on a machine where the
trivial parallel loop's compile took 0.85-0.95 s): glass_sphere with ``rqmc-padded``
25.9 and 23.0 s before, 14.3 and 12.4 s after; office with ``mc`` 24.3 s before, 12.0 s
after; the same images, and about the same CPU time in all (17-21 s).
"""

from __future__ import annotations

import functools
import hashlib
import os
import signal
import sys
import warnings
from pathlib import Path

import numba
import numpy as np
from numba.core.caching import CacheImpl, NullCache
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import CPUDispatcher

__all__ = ["bind", "compile_aside", "compiled", "jit"]

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def _package_digest(stamps) -> str:
    """SHA-256 of the package's modules (``stamps``: their paths, mtimes and sizes, so
    that an edit while the process runs is hashed anew)."""
    h = hashlib.sha256()
    for path, _, _ in stamps:
        h.update(Path(path).name.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def package_stamp() -> str:
    """The digest of bdpt's own modules (the top-level ones, where every kernel is)."""
    stats = ((str(f), f.stat()) for f in sorted(_PACKAGE.glob("*.py")))
    return _package_digest(tuple((f, st.st_mtime_ns, st.st_size) for f, st in stats))


class _PackageStampLocator:
    """The cache locator Numba would pick for a bdpt kernel, with :func:`package_stamp`
    added to the source file's own stamp (any other function: none, left to Numba)."""

    def __init__(self, inner):
        self._inner = inner

    @classmethod
    def from_function(cls, py_func, py_file):
        if Path(py_file).resolve().parent != _PACKAGE:
            return None
        for other in CacheImpl._locator_classes:
            if other is not cls:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
        return None

    def ensure_cache_path(self):
        return self._inner.ensure_cache_path()

    def get_cache_path(self):
        return self._inner.get_cache_path()

    def get_source_stamp(self):
        return self._inner.get_source_stamp(), package_stamp()

    def get_disambiguator(self):
        return self._inner.get_disambiguator()


if _PackageStampLocator not in CacheImpl._locator_classes:
    CacheImpl._locator_classes.insert(0, _PackageStampLocator)

_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)

#: (kernel, type key of its arguments) -> the compiled function :func:`bind` gave
_BOUND: dict = {}


class _KernelOnly(CPUDispatcher):
    """The dispatcher of a kernel compiled without the wrappers that let Python (or a
    ``cfunc`` pointer) call it: other kernels call it, Python may not."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__qualname__} is a helper of other kernels, "
                        f"compiled without a Python entry point: call it from a kernel")


def jit(func=None, *, parallel: bool = False, inline: str = "never", python: bool = True):
    """Compile ``func`` with the project's fixed options.

    Usable bare (``@jit``) or with arguments (``@jit(inline="always")``). ``python=False``
    is for a kernel that only other kernels call: Numba then builds neither its CPython
    nor its cfunc wrapper (see the module docstring for what that saves), and a call
    from Python raises TypeError.
    """

    def wrap(f):
        if python or numba.config.DISABLE_JIT:
            return numba.njit(parallel=parallel, inline=inline, **_OPTIONS)(f)
        options = dict(_OPTIONS)
        cache = options.pop("cache")
        disp = _KernelOnly(py_func=f, locals={}, targetoptions=dict(
            options, nopython=True, boundscheck=None, parallel=parallel, inline=inline,
            no_cpython_wrapper=True, no_cfunc_wrapper=True))
        if cache:
            disp.enable_caching()
        return disp

    return wrap if func is None else wrap(func)


def type_key(value):
    """A hashable key of what Numba's type of ``value`` depends on, or None for a value it
    does not cover: equal keys mean equal Numba types.

    An array's type is its dtype, dimensions, layout (C, F or any), whether it is
    read-only and whether it is aligned (``numba.typeof``); a tuple's is its class and
    its items' types; a Python int's is int64 when its magnitude has fewer than 64 bits
    (Numba types a larger one otherwise, or not at all). Computing it takes microseconds
    where ``typeof`` takes hundreds for a namedtuple of arrays.
    """
    if isinstance(value, np.ndarray):
        flags = value.flags
        layout = "C" if flags.c_contiguous else "F" if flags.f_contiguous else "A"
        return type(value), value.dtype, value.ndim, layout, flags.writeable, flags.aligned
    if isinstance(value, tuple):
        items = tuple(type_key(v) for v in value)
        return None if None in items else (type(value), items)
    kind = type(value)
    if kind is bool or kind is float:
        return kind
    if kind is int:
        return kind if value.bit_length() < 64 else None
    if isinstance(value, np.number | np.bool_):
        return np.generic, value.dtype
    return None


def bind(kernel, *args):
    """The compiled function ``kernel`` runs for arguments of the types of ``args``
    (compiled, or loaded from the cache, if it is not yet).

    A call through the dispatcher types every argument anew, and a namedtuple of arrays
    is typed element by element in Python: about 10 µs for a call of
    :func:`bdpt.subpaths.step`, with the GIL held. The renderer calls each kernel with
    arguments of the same types thousands of times a render, so it binds each kernel
    once; the function returned must be called with arguments of exactly those types
    (it does not check them). Bindings are kept, by :func:`type_key`, so that each
    render does not type its arguments again (half a millisecond a kernel).
    """
    key = type_key(args)
    entry = None if key is None else _BOUND.get((kernel, key))
    if entry is None:
        entry = kernel.compile(_signature(kernel, args))
        if key is not None:
            _BOUND[kernel, key] = entry
    return entry


def _signature(kernel, args):
    """The Numba types of ``args`` as ``kernel``'s dispatcher types them."""
    return tuple(kernel.typeof_pyval(a) for a in args)


def compiled(kernel, *args) -> bool:
    """Whether ``kernel`` has code for the types of ``args`` without compiling any: bound
    or compiled in this process, or in the on-disk cache."""
    key = type_key(args)
    if key is not None and (kernel, key) in _BOUND:
        return True
    sig = _signature(kernel, args)
    return sig in kernel.overloads or _on_disk(kernel, sig)


def _on_disk(kernel, sig) -> bool:
    """Whether the on-disk cache holds ``kernel``'s code for ``sig`` (its index read, as
    Numba's ``Cache.load_overload`` reads it, nothing loaded)."""
    cache = kernel._cache
    try:
        index = cache._cache_file._load_index()
        return cache._index_key(sig, kernel.targetctx.codegen()) in index
    except (AttributeError, OSError, ValueError, EOFError):  # no cache, or unreadable
        return False


def _cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1


class Aside:
    """A kernel compiling in a child process into the on-disk cache
    (:func:`compile_aside`); :meth:`join` waits for it."""

    def __init__(self, pid: int):
        self.pid = pid

    def join(self) -> bool:
        """Wait for the child; whether it compiled and saved the kernel."""
        if self.pid is None:
            return False
        pid, self.pid = self.pid, None
        try:
            _, status = os.waitpid(pid, 0)
        except BaseException:  # interrupted while waiting: the child is no longer wanted
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise
        return os.waitstatus_to_exitcode(status) == 0

    def __del__(self):
        # never joined (the render stopped before its first batch): not left a zombie
        if self.pid is not None:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except (OSError, TypeError, AttributeError):  # reaped, or the interpreter exits
                pass


def compile_aside(calls) -> Aside | None:
    """Compile each ``(kernel, args)`` of ``calls``, in turn, for the types of its
    ``args`` in a forked child process, which saves them to the on-disk cache and exits,
    while this process compiles something else; once :meth:`Aside.join` returns,
    compiling a kernel that calls them loads them from the cache.

    Numba compiles one function at a time in a process (a global lock), so on a cold
    cache a render's compile of its kernels is serial; a second process is the only way
    to give part of it to a second core. Returns None, compiling nothing, where that
    cannot help: one CPU, no ``fork`` (only Linux is trusted with it in a threaded
    process), every kernel already compiled or cached, a kernel without a disk cache, or
    no memory for another process. The child forks holding Numba's compiler lock, so no
    other thread of this process is mid-compile when it does; it only compiles (it runs
    no kernel, touches no thread pool), and leaves through ``os._exit``: no exit handler,
    no buffered output of this process runs twice.
    """
    if not sys.platform.startswith("linux") or _cpus() < 2 or numba.config.DISABLE_JIT:
        return None
    todo = [(kernel, _signature(kernel, args)) for kernel, args in calls
            if not isinstance(kernel._cache, NullCache) and not compiled(kernel, *args)]
    if not todo:
        return None
    with global_compiler_lock, warnings.catch_warnings():
        # Python 3.12 warns of forking a threaded process: safe here (see above)
        warnings.filterwarnings("ignore", "This process .* is multi-threaded",
                                DeprecationWarning)
        try:
            pid = os.fork()
        except OSError:  # no memory for another process: compile here, in turn
            return None
        if pid == 0:  # the child: compile, save, leave
            code = 1
            try:
                for kernel, sig in todo:
                    kernel.compile(sig)
                code = 0 if all(_on_disk(kernel, sig) for kernel, sig in todo) else 1
            finally:
                os._exit(code)
    return Aside(pid)
