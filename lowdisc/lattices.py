"""Rank-1 lattices: Fibonacci lattices, Korobov vectors and component-by-component search.

A rank-1 lattice with ``n`` points and generating vector ``z`` is
:math:`x_i = \\{ i z / n \\}`, ``i = 0..n-1``. Shifted by any vector modulo 1 it is the
same kind of point set, which is why the paper prefers lattices as the basis of
Cranley–Patterson rotations: shift-invariant discrepancies (periodic L2, torus) do not
change under the rotation.
"""

from __future__ import annotations

import math

import numpy as np

from . import _lattice_kernels as _k
from ._threads import run_chunks
from ._validate import as_int, as_out, check_output_size

__all__ = [
    "fibonacci",
    "fibonacci_lattice",
    "rank1_lattice",
    "korobov_vector",
    "good_lattice_vector",
    "lattice_criterion",
]

_MAX_N = 2**31  # keeps i * z_j inside int64 in the kernels
# The direct CBC search costs O(d n^2); past this a composite n would take hours.
_MAX_COMPOSITE_CBC = 2**17
_FIB_MAX_K = 46  # F_46 = 1,836,311,903 < 2**31 <= F_47
# P_2 weight that turns the criterion into the squared wrap-around L2 discrepancy
# (times (4/3)^d): 3/2 - x(1 - x) = 4/3 (1 + (3/4) B_2(x)) and 2 pi^2 gamma = 3/4.
WRAPAROUND_WEIGHT = 3.0 / (8.0 * math.pi**2)


def fibonacci(k: int) -> int:
    """The Fibonacci number F_k with F_1 = F_2 = 1.

    Examples
    --------
    >>> from lowdisc.lattices import fibonacci
    >>> [fibonacci(k) for k in range(1, 11)]
    [1, 1, 2, 3, 5, 8, 13, 21, 34, 55]
    """
    k = as_int(k, "k", minimum=1)
    a, b = 1, 1
    for _ in range(k - 2):
        a, b = b, a + b
    return b if k > 1 else a


def _generating_vector(z, n: int, d: int | None) -> np.ndarray:
    arr = np.asarray(z)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.size == 0:
        raise ValueError(f"z must be a non-empty 1-D array; got shape {arr.shape}")
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"z must be an array of integers; got dtype {arr.dtype}")
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"z must be a non-empty 1-D array; got shape {arr.shape}")
    if d is not None and arr.size != d:
        raise ValueError(f"z must have length d={d}; got length {arr.size}")
    bad = [int(v) for v in arr if math.gcd(int(v), n) != 1]
    if bad:
        raise ValueError(
            f"every z_j must be coprime to n={n} (else that projection repeats points); "
            f"got z_j = {bad[:8]}"
        )
    return np.asarray(arr % n, dtype=np.int64)


def rank1_lattice(n: int, z, *, d: int | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """The ``n``-point rank-1 lattice with generating vector ``z``.

    Parameters
    ----------
    n : int
        Number of points, ``1 <= n <= 2**31``.
    z : array_like of int
        Generating vector; every component coprime to ``n``.
    d : int, optional
        Expected dimension: when given, ``z`` must have this length.
    out : numpy.ndarray, optional
        A preallocated C-contiguous float64 ``(n, len(z))`` array to fill and return.

    Returns
    -------
    numpy.ndarray
        ``(n, len(z))`` points :math:`\\{ i z / n \\}`; each coordinate is ``k / n`` for an
        integer k, computed exactly.

    Notes
    -----
    Since every :math:`z_j` is coprime to ``n``, every one-dimensional projection is the
    regular grid :math:`\\{0, 1/n, \\ldots, (n-1)/n\\}` [1]_.

    References
    ----------
    .. [1] I. H. Sloan and S. Joe, *Lattice Methods for Multiple Integration*, Oxford,
       1994.

    Examples
    --------
    >>> from lowdisc import rank1_lattice
    >>> rank1_lattice(5, [1, 2])
    array([[0. , 0. ],
           [0.2, 0.4],
           [0.4, 0.8],
           [0.6, 0.2],
           [0.8, 0.6]])
    """
    n = as_int(n, "n", minimum=1, maximum=_MAX_N)
    if d is not None:
        d = as_int(d, "d", minimum=1)
    zv = _generating_vector(z, n, d)
    out = as_out(out, (n, zv.size))
    run_chunks(_k.rank1_rows, n, _k.rank1_chunk(zv.size), n, zv, out)
    return out


def fibonacci_lattice(k: int) -> np.ndarray:
    """The Fibonacci lattice with :math:`F_k` points, :math:`(i/F_k, \\{i F_{k-1}/F_k\\})`.

    Parameters
    ----------
    k : int
        Fibonacci index, ``3 <= k <= 46`` (2 to 1,836,311,903 points).

    Returns
    -------
    numpy.ndarray
        ``(F_k, 2)`` points.

    Notes
    -----
    Consecutive Fibonacci numbers are coprime, so this is a rank-1 lattice with
    ``z = (1, F_{k-1})``; among 2-D lattices it has nearly the smallest discrepancy for
    its size [1]_ and is a basis the paper pads and rotates.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM, 1992, Section 5.2.

    Examples
    --------
    >>> from lowdisc import fibonacci_lattice
    >>> fibonacci_lattice(5)  # F_5 = 5, F_4 = 3
    array([[0. , 0. ],
           [0.2, 0.6],
           [0.4, 0.2],
           [0.6, 0.8],
           [0.8, 0.4]])
    """
    k = as_int(k, "k", minimum=3, maximum=_FIB_MAX_K)
    return rank1_lattice(fibonacci(k), [1, fibonacci(k - 1)])


def korobov_vector(n: int, d: int, a: int) -> np.ndarray:
    """Korobov's generating vector :math:`(1, a, a^2, \\ldots, a^{d-1}) \\bmod n`.

    Parameters
    ----------
    n : int
        Number of lattice points, ``2 <= n <= 2**31``.
    d : int
        Dimension, ``d >= 1``.
    a : int
        Multiplier, ``1 <= a < n`` and coprime to ``n``.

    Examples
    --------
    >>> from lowdisc import korobov_vector
    >>> korobov_vector(13, 4, 5)
    array([ 1,  5, 12,  8])
    """
    n = as_int(n, "n", minimum=2, maximum=_MAX_N)
    d = as_int(d, "d", minimum=1)
    a = as_int(a, "a", minimum=1, maximum=n - 1)
    check_output_size(d, what="generating vector", hint="use a smaller d")
    if math.gcd(a, n) != 1:
        raise ValueError(f"a must be coprime to n={n}; gcd({a}, {n}) = {math.gcd(a, n)}")
    z = np.empty(d, np.int64)
    v = 1
    for j in range(d):
        z[j] = v
        v = v * a % n
    return z


def _weights(weights, d: int) -> np.ndarray:
    if weights is None:
        return np.full(d, WRAPAROUND_WEIGHT)
    w = np.asarray(weights)
    if w.dtype == object or not (np.issubdtype(w.dtype, np.integer)
                                 or np.issubdtype(w.dtype, np.floating)):
        raise TypeError(f"weights must be real numbers; got dtype {w.dtype}")
    w = w.astype(np.float64)
    if w.ndim == 0:
        w = np.full(d, float(w))
    if w.shape != (d,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(
            f"weights must be a positive scalar or {d} positive numbers; got {weights!r}"
        )
    return w


def lattice_criterion(n: int, z, *, weights=None) -> float:
    """The shift-invariant P_2 criterion of the lattice ``(n, z)``.

    .. math:: P_2 = -1 + \\frac{1}{n}\\sum_{i<n} \\prod_j \\bigl(1 + \\gamma_j\\,
       2\\pi^2 B_2(\\{i z_j/n\\})\\bigr),\\quad B_2(x) = x^2 - x + \\tfrac16.

    It is the worst-case squared error of the lattice rule in the weighted Korobov space
    of smoothness 2, and the mean squared error of its random shifts there. With the
    default weights :math:`\\gamma_j = 3/(8\\pi^2)` it equals :math:`(3/4)^d` times the
    squared wrap-around (periodic) L2 discrepancy.
    """
    n = as_int(n, "n", minimum=1, maximum=_MAX_N)
    zv = _generating_vector(z, n, None)
    w = _weights(weights, zv.size)
    check_output_size(n, what="criterion workspace", hint="use a smaller n")
    prod = np.ones(n)
    for j in range(zv.size):
        _k.cbc_update(n, prod, w[j], int(zv[j]))
    with np.errstate(over="ignore", invalid="ignore"):
        value = float(prod.sum() / n - 1.0)
    if not np.isfinite(value):
        raise ValueError(
            "the criterion overflowed float64: the weights are too large for this "
            f"dimension (largest weight {w.max():g}); use smaller weights"
        )
    return value


def _is_prime(n: int) -> bool:
    if n < 2:
        return False
    return all(n % p for p in range(2, math.isqrt(n) + 1))


def _primitive_root(p: int) -> int:
    m, factors, f = p - 1, set(), 2
    while f * f <= m:
        while m % f == 0:
            factors.add(f)
            m //= f
        f += 1
    if m > 1:
        factors.add(m)
    for g in range(2, p):
        if all(pow(g, (p - 1) // q, p) != 1 for q in factors):
            return g
    return 1  # p = 2


def _cbc_errors_fft(n: int, prod: np.ndarray, gamma: float, order: np.ndarray) -> np.ndarray:
    """Fast CBC (Nuyens and Cools 2006): all candidates z = g^c at once by one FFT.

    With i = g^a and z = g^c (mod the prime n), i z = g^(a+c), so the sum over i != 0 is
    a cyclic correlation of prod[g^a] with omega(g^k), O(n log n) instead of O(n^2).
    """
    omega = 2.0 * np.pi**2 * ((order / n) ** 2 - order / n + 1.0 / 6.0)
    p_perm = prod[order]
    corr = np.fft.irfft(np.conj(np.fft.rfft(p_perm)) * np.fft.rfft(omega), n=n - 1)
    # sum_i prod[i] (1 + gamma omega(i z)) = sum(prod) + gamma (prod[0] omega(0) + corr)
    return prod.sum() + gamma * (prod[0] * (np.pi**2 / 3.0) + corr)


def good_lattice_vector(n: int, d: int, *, weights=None) -> np.ndarray:
    """A generating vector found by component-by-component (CBC) search.

    Parameters
    ----------
    n : int
        Number of lattice points, ``2 <= n <= 2**31``; a prime ``n`` uses the fast
        O(d n log n) algorithm, others the direct O(d n^2) one (``n <= 2**17``).
    d : int
        Dimension, ``d >= 1``.
    weights : float or array_like, optional
        Product weights :math:`\\gamma_j` of the P_2 criterion (see
        :func:`lattice_criterion`). The default makes it the wrap-around L2 discrepancy.

    Returns
    -------
    numpy.ndarray
        int64 vector ``z`` with ``z[0] = 1``; each later component minimises the
        criterion of the first ``j + 1`` components given the earlier ones, over all
        ``1 <= z_j <= n/2`` coprime to ``n`` (z and n - z are equivalent).

    Notes
    -----
    CBC vectors achieve the optimal rate of the P_2 criterion, :math:`O(n^{-2+\\delta})`
    for prime n [1]_; the fast version follows [2]_.

    References
    ----------
    .. [1] F. Y. Kuo, "Component-by-component constructions achieve the optimal rate of
       convergence for multivariate integration in weighted Korobov and Sobolev spaces",
       J. Complexity 19 (2003), 301-320.
    .. [2] D. Nuyens and R. Cools, "Fast algorithms for component-by-component
       construction of rank-1 lattice rules in shift-invariant reproducing kernel
       Hilbert spaces", Math. Comp. 75 (2006), 903-920.

    Examples
    --------
    >>> from lowdisc import good_lattice_vector
    >>> good_lattice_vector(89, 2)  # the Fibonacci lattice: F_11 = 89, F_10 = 55 = 89 - 34
    array([ 1, 34])
    """
    n = as_int(n, "n", minimum=2, maximum=_MAX_N)
    d = as_int(d, "d", minimum=1)
    prime = _is_prime(n)
    if not prime and n > _MAX_COMPOSITE_CBC:
        raise ValueError(
            f"n={n} is composite: the direct search costs O(d n^2) and is limited to "
            f"n <= {_MAX_COMPOSITE_CBC}; use a prime n (fast CBC, O(d n log n))"
        )
    check_output_size(d, what="generating vector", hint="use a smaller d")
    # prod, the candidates, their errors and the FFT buffers: about six n-arrays.
    check_output_size(n, 6, what="CBC workspace", hint="use a smaller n")
    w = _weights(weights, d)
    z = np.ones(d, np.int64)
    prod = np.ones(n)
    _k.cbc_update(n, prod, w[0], 1)
    if prime and n > 2:
        g = _primitive_root(n)
        order = np.array([pow(g, a, n) for a in range(n - 1)], dtype=np.int64)
        candidates = order
    else:
        candidates = np.array([c for c in range(1, n // 2 + 1) if math.gcd(c, n) == 1],
                              dtype=np.int64)
    for j in range(1, d):
        if prime and n > 2:
            errors = _cbc_errors_fft(n, prod, w[j], order)
            # z and n - z tie exactly (B_2 is symmetric) but FFT rounding splits them:
            # among candidates equal to the minimum up to rounding, take the least.
            folded = np.minimum(candidates, n - candidates)
            near = errors <= errors.min() + 1e-12 * abs(errors.min())
            zj = int(folded[near].min())
        else:
            errors = _k.cbc_errors_naive(n, prod, w[j], candidates)
            zj = int(candidates[int(np.argmin(errors))])
        z[j] = zj
        _k.cbc_update(n, prod, w[j], zj)
    return z
