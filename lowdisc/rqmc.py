"""The randomized quasi-Monte Carlo estimator and its replication error estimate.

From r independent randomized replications of an m-point set (Kollig and Keller 2002,
eq. (8)-(9)), with :math:`\\mu_k = \\frac1m \\sum_i f(x_{ik})` the mean of replication k,

.. math::

    \\hat\\mu = \\frac1r \\sum_k \\mu_k, \\qquad
    \\hat\\sigma^2 = \\frac{1}{r(r-1)} \\sum_k (\\mu_k - \\hat\\mu)^2 .

:math:`\\hat\\mu` is unbiased when every randomized point is uniform, and
:math:`\\hat\\sigma^2` is an unbiased estimate of its variance because the replications
are independent (whatever the dependence between the points of one replication).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ._validate import as_float

__all__ = ["rqmc_estimate", "RQMCEstimate"]


@dataclass(frozen=True)
class RQMCEstimate:
    """The result of :func:`rqmc_estimate`.

    Attributes
    ----------
    mean : float or numpy.ndarray
        :math:`\\hat\\mu`, the mean of the replication means (shape of ``values[0, 0]``).
    variance : float or numpy.ndarray
        :math:`\\hat\\sigma^2`, the estimated variance of ``mean`` (not of one sample).
    stderr : float or numpy.ndarray
        :math:`\\hat\\sigma`, the standard error of ``mean``.
    replication_means : numpy.ndarray
        :math:`\\mu_k`, shape ``(r, ...)``.
    replications, points : int
        ``r`` and ``m``.
    """

    mean: float | np.ndarray
    variance: float | np.ndarray
    stderr: float | np.ndarray
    replication_means: np.ndarray
    replications: int
    points: int

    @property
    def n(self) -> int:
        """Total number of function values, ``r * m``."""
        return self.replications * self.points

    def ci(self, level: float = 0.95) -> tuple:
        """The two-sided Student-t confidence interval at ``level``.

        :math:`\\hat\\mu \\pm t_{(1 + \\text{level})/2,\\, r-1}\\, \\hat\\sigma`: exact when
        the replication means are normal, and close to it for a few replications of
        smooth integrands, whose means are already nearly normal.

        Returns
        -------
        tuple
            ``(low, high)``, each of the shape of ``mean``.
        """
        level = as_float(level, "level", minimum=0.0, maximum=1.0,
                         open_minimum=True, open_maximum=True)
        half = self.half_width(level)
        if np.ndim(self.mean) == 0:
            return float(self.mean - half), float(self.mean + half)
        return self.mean - half, self.mean + half

    def half_width(self, level: float = 0.95):
        """Half the width of :meth:`ci` at ``level``."""
        from scipy import stats  # here, not at import: only the interval needs it

        t = stats.t.ppf(0.5 + level / 2.0, self.replications - 1)
        return t * self.stderr


def from_replication_means(mu: np.ndarray, m: int) -> RQMCEstimate:
    """The estimate from the ``(r, ...)`` replication means (r >= 2, finite)."""
    r = mu.shape[0]
    mean = mu.mean(axis=0)
    variance = ((mu - mean) ** 2).sum(axis=0) / (r * (r - 1))
    stderr = np.sqrt(variance)
    if mu.ndim == 1:
        mean, variance, stderr = float(mean), float(variance), float(stderr)
    return RQMCEstimate(mean, variance, stderr, mu, r, m)


def rqmc_estimate(values) -> RQMCEstimate:
    """The RQMC estimate, its variance and a confidence interval from replicated values.

    Parameters
    ----------
    values : array_like
        ``(r, m)`` function values, ``values[k, i] = f(x_ik)`` for point i of replication
        k, or ``(r, m, ...)`` for several integrands at once; ``r >= 2``, all finite.

    Returns
    -------
    RQMCEstimate
        ``mean``, ``variance`` (of the mean), ``stderr`` and ``ci(level)``.

    Warns
    -----
    RuntimeWarning
        When every replication holds the same values though the values vary: the
        replications are not independent randomizations (most likely an unscrambled
        sampler, or one engine per replication made with the same seed), so the
        variance, ``stderr`` and ``ci`` are zero and say nothing about the error.

    Raises
    ------
    ValueError
        For fewer than 2 replications (no variance estimate exists), no points, or
        values that are NaN or infinite.

    Notes
    -----
    See the module docstring: :math:`\\hat\\mu = \\frac1r\\sum_k\\mu_k` and
    :math:`\\hat\\sigma^2 = \\frac{1}{r(r-1)}\\sum_k(\\mu_k - \\hat\\mu)^2` (Kollig and
    Keller 2002, eq. (9)); the interval is Student's t with r - 1 degrees of freedom.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import rqmc_estimate
    >>> est = rqmc_estimate([[1.0, 3.0], [2.0, 4.0], [3.0, 5.0]])  # means 2, 3, 4
    >>> est.mean, est.variance, est.stderr
    (3.0, 0.3333333333333333, 0.5773502691896257)
    >>> lo, hi = est.ci(0.95)
    >>> round(lo, 4), round(hi, 4)
    (0.5159, 5.4841)
    """
    if isinstance(values, (str, bytes)) or values is None:
        raise TypeError(f"values must be an array of numbers; got {type(values).__name__}")
    arr = np.asarray(values)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number)
                                   or arr.dtype == np.bool_) or np.iscomplexobj(arr):
        raise TypeError(f"values must be an array of real numbers; got dtype {arr.dtype}")
    if arr.ndim < 2:
        raise ValueError(
            f"values must have shape (r, m) or (r, m, ...): replications first, then the "
            f"points of each; got shape {arr.shape}"
        )
    r, m = arr.shape[:2]
    if r < 2:
        raise ValueError(
            f"a variance estimate needs at least 2 independent replications; got r = {r} "
            f"(values of shape {arr.shape})"
        )
    if m < 1:
        raise ValueError(f"every replication needs at least one point; got shape {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr)
    if bad.any():
        k, i = np.argwhere(bad)[0][:2]
        raise ValueError(
            f"values must be finite; {int(bad.sum())} are NaN or infinite (the first at "
            f"replication {k}, point {i})"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        means = arr.mean(axis=1)
        est = from_replication_means(means, m) if np.all(np.isfinite(means)) else None
    if est is None or not np.all(np.isfinite(est.variance)):
        raise ValueError(
            "values are finite but too large: a replication mean or the variance "
            f"overflows float64 (largest magnitude {np.abs(arr).max():g}); rescale the "
            "integrand"
        )
    _warn_if_identical(arr)
    return est


def _warn_if_identical(arr: np.ndarray) -> None:
    """Warn when all replications are the same values (see :func:`rqmc_estimate`). A
    constant integrand's identical values are exact, not suspect, and pass silently."""
    first = arr[0]
    if np.array_equal(arr, np.broadcast_to(first, arr.shape)) and not np.all(
            first == first.flat[0]):
        warnings.warn(
            f"all {arr.shape[0]} replications are identical, so the error estimate is "
            "zero and meaningless: the points were not independently randomized (likely "
            "an unscrambled sampler, or the same seed for every replication)",
            RuntimeWarning, stacklevel=3)
