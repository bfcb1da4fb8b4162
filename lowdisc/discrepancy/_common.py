"""Input handling shared by the discrepancy functions."""

from __future__ import annotations

import numpy as np

from .._validate import as_points


def as_sample(x, name: str = "x"):
    """``x`` as a float64 array ``(r, n, d)`` of points in [0, 1], and whether it was
    given with a leading replication axis.

    Discrepancy is defined on the closed cube, so coordinates equal to 1 are accepted.
    """
    if x is None or isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be an array of points; got {type(x).__name__}")
    ndim = np.ndim(x)
    if ndim not in (2, 3):
        raise ValueError(
            f"{name} must be an array of points of shape (n, d), or (r, n, d) for r point "
            f"sets; got shape {np.shape(x)}"
        )
    if ndim == 3 and np.shape(x)[0] == 0:
        raise ValueError(f"{name} must hold at least one point set; got shape {np.shape(x)}")
    arr = as_points(x, name, closed=True, ndim=ndim)
    return (arr, True) if ndim == 3 else (arr[None], False)


def check_dimension(d: int, maximum: int, what: str, instead: str) -> None:
    """Raise a ValueError when ``d`` exceeds what ``what`` supports."""
    if d > maximum:
        raise ValueError(f"{what} supports d <= {maximum}; got d = {d}. {instead}")


def finish(values, batched: bool):
    """One float for a single point set, an array of shape (r,) for a batch."""
    out = np.asarray(values, dtype=np.float64)
    return out if batched else float(out[0])
