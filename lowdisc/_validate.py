"""Validation at the Python boundary: nothing reaches a kernel unchecked.

Every helper names the argument, the value it got and what is allowed, so a user's
mistake reads as a sentence rather than a traceback from inside Numba.
"""

from __future__ import annotations

import numbers
import os

import numpy as np

__all__ = [
    "as_int",
    "as_choice",
    "as_points",
    "as_float",
    "check_output_size",
    "OutputTooLargeError",
    "as_out",
]


def as_int(value, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as a Python int within ``[minimum, maximum]``.

    Integral floats are refused too: ``n=1e6`` is a float, and silently truncating a
    float like 2.5 is worse than asking for ``int(...)``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(
            f"{name} must be an integer; got {value!r} of type {type(value).__name__}"
        )
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be at least {minimum}; got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be at most {maximum}; got {value}")
    return value


def as_float(value, name: str, *, minimum: float | None = None, maximum: float | None = None,
             open_minimum: bool = False, open_maximum: bool = False) -> float:
    """``value`` as a finite Python float within the given bounds."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(
            f"{name} must be a real number; got {value!r} of type {type(value).__name__}"
        )
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite; got {value}")
    if minimum is not None and (value < minimum or (open_minimum and value == minimum)):
        op = ">" if open_minimum else ">="
        raise ValueError(f"{name} must be {op} {minimum}; got {value}")
    if maximum is not None and (value > maximum or (open_maximum and value == maximum)):
        op = "<" if open_maximum else "<="
        raise ValueError(f"{name} must be {op} {maximum}; got {value}")
    return value


def as_choice(value, name: str, choices) -> object:
    """``value`` if it is one of ``choices``, else a ValueError listing them."""
    try:
        ok = value in choices
    except TypeError:  # unhashable
        ok = False
    if not ok:
        shown = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{value!r} is not a valid {name}. It must be one of {{{shown}}}")
    return value


def as_points(x, name: str = "x", *, closed: bool = True, ndim: int = 2, min_rows: int = 1,
              copy: bool = False) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of points in the unit cube.

    Parameters
    ----------
    closed : bool
        Allow coordinates equal to 1 (``[0, 1]``) rather than only ``[0, 1)``.
    ndim : int
        Required number of axes (2 for ``(n, d)``, 3 for ``(r, n, d)``).
    min_rows : int
        Minimum number of points.
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be an array of numbers; got {type(x).__name__}")
    arr = np.asarray(x)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise TypeError(f"{name} must be an array of real numbers; got dtype {arr.dtype}")
    if np.iscomplexobj(arr):
        raise TypeError(f"{name} must be real; got dtype {arr.dtype}")
    if arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions; got shape {arr.shape}")
    if arr.shape[-2] < min_rows:
        raise ValueError(f"{name} must hold at least {min_rows} point(s); got shape {arr.shape}")
    if arr.shape[-1] < 1:
        raise ValueError(f"{name} must have at least one coordinate; got shape {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if copy and arr is x:
        arr = arr.copy()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    lo, hi = arr.min(), arr.max()
    if lo < 0.0 or hi > 1.0 or (not closed and hi >= 1.0):
        bound = "[0, 1]" if closed else "[0, 1)"
        raise ValueError(
            f"{name} must lie in {bound}; its values range over [{float(lo)!r}, {float(hi)!r}]"
        )
    return arr


# Outputs up to this many bytes are allocated without asking how much memory is free.
_ALWAYS_FITS = 1 << 24


def _available_memory() -> int:
    """Physical memory available now, in bytes (a generous bound when unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def check_output_size(*shape: int, itemsize: int = 8, what: str = "output",
                      hint: str = "ask for fewer points or generate them in chunks "
                                  "(e.g. Halton.points over index ranges)") -> None:
    """Fail fast, before allocating, when an array of ``shape`` would not fit in memory."""
    nbytes = itemsize
    for s in shape:
        nbytes *= int(s)
    if nbytes <= _ALWAYS_FITS:
        return  # reading /proc/meminfo costs more than generating a small output
    avail = _available_memory()
    if nbytes > avail:
        raise OutputTooLargeError(
            f"the {what} of shape {tuple(int(s) for s in shape)} needs {nbytes / 2**30:.1f} GiB "
            f"but only {avail / 2**30:.1f} GiB is available; {hint}"
        )


class OutputTooLargeError(ValueError, MemoryError):
    """A request whose output would not fit in memory (a ValueError and a MemoryError)."""


def as_out(out, shape: tuple[int, ...], name: str = "out") -> np.ndarray:
    """A caller's preallocated output: a writable C-contiguous float64 array of ``shape``.

    Passing ``out`` avoids allocating (and page-faulting) a fresh array on every call.
    """
    if out is None:
        check_output_size(*shape, what="output")
        return np.empty(shape)
    if not isinstance(out, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray or None; got {type(out).__name__}")
    if out.dtype != np.float64 or out.shape != tuple(shape):
        raise ValueError(
            f"{name} must be a float64 array of shape {tuple(shape)}; "
            f"got dtype {out.dtype} and shape {out.shape}"
        )
    if not (out.flags.c_contiguous and out.flags.writeable):
        raise ValueError(f"{name} must be C-contiguous and writeable")
    return out
