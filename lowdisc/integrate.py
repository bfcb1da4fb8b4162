"""Adaptive randomized quasi-Monte Carlo integration over the unit cube.

:func:`integrate` keeps ``r`` independent randomizations of an extensible point sequence
and doubles either the points of every replication or the number of replications until
the Student-t confidence interval of :func:`lowdisc.rqmc_estimate` is narrower than the
tolerance, in the manner of QMCPy's ``CubQMCRepStudentT``. Doubling the points reuses every
value already computed (the sequences are extensible), and the replications stay
independent, so the error estimate remains valid at every step.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ._hash import hash2_array
from ._seed import as_key
from ._validate import as_choice, as_float, as_int
from .halton import halton
from .monte_carlo import fill_uniform
from .owen import plan, scramble_index_rows
from .primes import MAX_DIMENSION, primes
from .randomize import cranley_patterson
from .rqmc import RQMCEstimate, from_replication_means

__all__ = ["integrate", "IntegrationResult", "METHODS"]

#: The randomized sequences :func:`integrate` can use.
METHODS = ("owen", "cranley-patterson", "mc")
_GROW = ("points", "replications")


def _replication_key(key, k: int) -> np.uint64:
    return hash2_array(key, k)[0]


def _block(method: str, key, start: int, count: int, d: int) -> np.ndarray:
    """Points ``start .. start + count - 1`` of one replication (keyed by ``key``)."""
    out = np.empty((count, d))
    if method == "mc":
        fill_uniform(key, start, out)
    elif method == "cranley-patterson":
        shift = fill_uniform(_replication_key(key, 2**40), 0, np.empty((1, d)))
        out = cranley_patterson(halton(count, d, start=start, scramble="faure"), shift[0])
    else:
        bases = primes(d)
        ks, inv, keys = plan(bases, key, np.arange(d))
        scramble_index_rows(np.arange(start, start + count, dtype=np.int64), bases, ks, inv,
                            keys, out)
    return out


def _evaluate(f, x: np.ndarray, k_expected: int | None) -> tuple[np.ndarray, bool]:
    """``f(x)`` checked, as ``(n, k)``, and whether ``f`` returned one value per point."""
    n = x.shape[0]
    y = np.asarray(f(x))
    if y.dtype == object or not (np.issubdtype(y.dtype, np.number) or y.dtype == np.bool_):
        raise TypeError(f"f must return real numbers; it returned dtype {y.dtype}")
    scalar = y.ndim == 1
    if scalar and y.shape[0] == n:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != n:
        raise ValueError(
            f"f must map points of shape (n, d) to values of shape (n,) or (n, k); for "
            f"n = {n} it returned shape {y.shape}"
        )
    if k_expected is not None and y.shape[1] != k_expected:
        raise ValueError(f"f returned {y.shape[1]} outputs per point, earlier {k_expected}")
    y = y.astype(np.float64, copy=False)
    if not np.all(np.isfinite(y)):
        raise ValueError(
            f"f returned {int((~np.isfinite(y)).sum())} NaN or infinite value(s) on {n} "
            f"points; the integrand must be finite on [0, 1)^d"
        )
    return y, scalar


@dataclass(frozen=True)
class IntegrationResult:
    """The result of :func:`integrate`.

    Attributes
    ----------
    estimate : RQMCEstimate
        The final replication estimate (``mean``, ``stderr``, ``ci``).
    n_evals : int
        Number of integrand evaluations used.
    converged : bool
        Whether the interval met the tolerance (False: the evaluation limit was hit).
    tolerance : float or numpy.ndarray
        The half-width aimed at, ``max(atol, rtol * |mean|)``.
    level : float
        Confidence level of the interval the tolerance applies to.
    method : str
    """

    estimate: RQMCEstimate
    n_evals: int
    converged: bool
    tolerance: float | np.ndarray
    level: float
    method: str

    @property
    def mean(self):
        """The integral estimate."""
        return self.estimate.mean

    @property
    def stderr(self):
        """Its standard error."""
        return self.estimate.stderr

    @property
    def half_width(self):
        """Half-width of the confidence interval at ``level``."""
        return self.estimate.half_width(self.level)

    def ci(self, level: float | None = None) -> tuple:
        """The Student-t interval (at ``self.level`` unless given)."""
        return self.estimate.ci(self.level if level is None else level)


def integrate(f, d: int, *, method: str = "owen", atol: float = 0.0, rtol: float = 1e-3,
              level: float = 0.95, r: int = 8, n_init: int = 256, max_evals: int = 2**22,
              grow: str = "points", seed=None) -> IntegrationResult:
    """Integrate ``f`` over :math:`[0, 1)^d` by adaptive randomized QMC.

    Parameters
    ----------
    f : callable
        Vectorised integrand: ``f(x)`` for points ``x`` of shape ``(n, d)`` returns shape
        ``(n,)``, or ``(n, k)`` for k integrands at once.
    d : int
        Dimension, ``1 <= d <= MAX_DIMENSION``.
    method : {"owen", "cranley-patterson", "mc"}
        ``"owen"``: Owen-scrambled Halton points (independent scrambles); ``"cranley-
        patterson"``: the Faure-scrambled Halton sequence, randomly shifted per replication
        (the paper's RQMC); ``"mc"``: independent uniform points.
    atol, rtol : float
        Stop when the half-width of the ``level`` interval is at most
        ``max(atol, rtol * |mean|)`` (for every output).
    level : float
        Confidence level of that interval, in (0, 1).
    r : int
        Number of independent replications to start with, ``r >= 2``.
    n_init : int
        Points per replication to start with.
    max_evals : int
        The evaluation budget; when doubling would exceed it, ``integrate`` stops and
        warns.
    grow : {"points", "replications"}
        Double the points of each replication (keeps the QMC convergence rate) or the
        number of replications (a more reliable interval, at the MC rate in r).
    seed : None, int, SeedSequence or Generator
        Keys the randomization; replication k depends only on ``(seed, k)``.

    Returns
    -------
    IntegrationResult
        ``mean``, ``stderr``, ``ci()``, ``n_evals`` and ``converged``.

    Warns
    -----
    UserWarning
        When the budget runs out before the tolerance is met.

    Notes
    -----
    Each step computes the replication means :math:`\\mu_k` and the estimate
    :math:`\\hat\\mu \\pm t_{(1+\\text{level})/2, r-1} \\hat\\sigma` of
    :func:`lowdisc.rqmc_estimate`. Stopping on the estimated error is a sequential test,
    so the final interval's coverage can fall slightly below ``level``; starting with
    more replications makes it closer.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import integrate
    >>> res = integrate(lambda x: np.prod(2 * x, axis=1), 3, rtol=1e-3, seed=7)
    >>> res.converged, abs(res.mean - 1.0) < 5e-3
    (True, True)
    """
    if not callable(f):
        raise TypeError(f"f must be callable; got {type(f).__name__}")
    d = as_int(d, "d", minimum=1, maximum=MAX_DIMENSION)
    method = as_choice(method, "method", METHODS)
    grow = as_choice(grow, "grow", _GROW)
    atol = as_float(atol, "atol", minimum=0.0)
    rtol = as_float(rtol, "rtol", minimum=0.0)
    if atol == 0.0 and rtol == 0.0:
        raise ValueError("atol and rtol are both 0: give a positive tolerance")
    level = as_float(level, "level", minimum=0.0, maximum=1.0, open_minimum=True,
                     open_maximum=True)
    reps = as_int(r, "r", minimum=2, maximum=2**20)
    m = as_int(n_init, "n_init", minimum=1, maximum=2**40)
    max_evals = as_int(max_evals, "max_evals", minimum=1)
    if reps * m > max_evals:
        raise ValueError(
            f"max_evals = {max_evals} is below the first step's r * n_init = {reps * m}"
        )
    key = as_key(seed)

    def evaluate(ks, start, count, k_out):
        x = np.concatenate([_block(method, _replication_key(key, k), start, count, d)
                            for k in ks])
        y, scalar = _evaluate(f, x, k_out)
        return y.reshape(len(ks), count, y.shape[1]).sum(axis=1), scalar

    sums, scalar = evaluate(range(reps), 0, m, None)
    k_out = sums.shape[1]
    n_evals = reps * m
    while True:
        mu = sums / m
        est = from_replication_means(mu[:, 0] if scalar else mu, m)
        tol = np.maximum(atol, rtol * np.abs(est.mean))
        if np.all(est.half_width(level) <= tol):
            converged = True
            break
        if 2 * n_evals > max_evals:
            converged = False
            warnings.warn(
                f"integrate stopped at {n_evals} evaluations (max_evals = {max_evals}) "
                f"before the {level:.0%} interval's half-width "
                f"{np.max(est.half_width(level)):.3g} met the tolerance {np.min(tol):.3g}",
                UserWarning,
                stacklevel=2,
            )
            break
        if grow == "points":
            sums = sums + evaluate(range(reps), m, m, k_out)[0]
            m *= 2
        else:
            sums = np.concatenate([sums, evaluate(range(reps, 2 * reps), 0, m, k_out)[0]])
            reps *= 2
        n_evals = reps * m
    if scalar:
        tol = float(tol)
    return IntegrationResult(est, n_evals, converged, tol, level, method)
