"""Randomizations of quasi-Monte Carlo point sets (Kollig and Keller 2002, Sections 4-5).

Each turns a deterministic point set P into random replications that keep its low
discrepancy while every single point becomes uniform on the unit cube, so the estimator
(1/r) sum_j (1/m) sum_i f(x_ij) is unbiased and its variance can be estimated from the
replications (:func:`lowdisc.rqmc_estimate`):

- :func:`cranley_patterson` / :func:`random_shifts` — a random shift modulo 1 (a rotation
  of the torus) per replication [1]_;
- :func:`padded_replications` — one 2-D basis pattern, shifted independently for each
  pair of dimensions (the paper's Section 4.2);
- :func:`latin_supercube` — independent uniform row permutations of low-dimensional
  blocks, then concatenation [2]_; :func:`latin_supercube_replications` permutes once and
  then makes Cranley–Patterson replications (the paper's Section 5.2);
- :func:`digital_shift` / :func:`random_digital_shifts` — exclusive-or of the binary
  digits with a random vector, the base-2 analogue of a shift that keeps digital nets
  digital nets.

All randomness is counter-based: shift k in dimension j is a hash of the seed and
``(k, j)``, so adding replications or dimensions never changes the existing ones.

References
----------
.. [1] R. Cranley and T. N. L. Patterson, "Randomization of number theoretic methods for
   multiple integration", SIAM J. Numer. Anal. 13 (1976), 904-914.
.. [2] A. B. Owen, "Latin supercube sampling for very high-dimensional simulations", ACM
   TOMACS 8(1), 1998, 71-102.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._hash import bounded, hash2, hash2_array
from ._jit import jit
from ._seed import as_key, as_seed_sequence
from ._validate import as_int, as_points, check_output_size
from .monte_carlo import random_points

__all__ = [
    "cranley_patterson",
    "random_shifts",
    "padded_replications",
    "latin_supercube",
    "latin_supercube_replications",
    "digital_shift",
    "random_digital_shifts",
]

_ONE_MINUS_EPS = 1.0 - 2.0**-53
_TWO53 = 9007199254740992.0
_MAX_REPLICATIONS = 2**31


def _as_shift(shift, d: int, name: str = "shift") -> np.ndarray:
    """A shift of shape (d,) or (r, d) in [0, 1), as float64."""
    if isinstance(shift, (str, bytes)) or shift is None:
        raise TypeError(f"{name} must be an array of numbers; got {type(shift).__name__}")
    arr = np.asarray(shift)
    if arr.dtype == object or not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
        raise TypeError(f"{name} must be an array of real numbers; got dtype {arr.dtype}")
    if arr.ndim not in (1, 2) or arr.shape[-1] != d:
        raise ValueError(
            f"{name} must have shape ({d},) or (r, {d}) for points of dimension {d}; "
            f"got shape {arr.shape}"
        )
    arr = np.asarray(arr, dtype=np.float64)
    if arr.size and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    if arr.size and (arr.min() < 0.0 or arr.max() >= 1.0):
        raise ValueError(
            f"{name} must lie in [0, 1); its values range over "
            f"[{float(arr.min())!r}, {float(arr.max())!r}]"
        )
    return arr


def _rotate(points: np.ndarray, shift: np.ndarray) -> np.ndarray:
    # x + s lies in [0, 2); subtracting 1 from a value in [1, 2) is exact and a sum that
    # rounds up to exactly 1 becomes 0. Only x = 1 with s near 1 can round to 2; the
    # clamp keeps that one below 1 too.
    y = points + shift
    np.subtract(y, 1.0, out=y, where=y >= 1.0)
    return np.minimum(y, _ONE_MINUS_EPS, out=y)


def cranley_patterson(points, shift) -> np.ndarray:
    """Shift points modulo 1: :math:`x_i \\oplus \\xi = (x_i + \\xi) \\bmod 1`.

    Parameters
    ----------
    points : array_like
        ``(n, d)`` points in [0, 1] (a coordinate equal to 1 is the same torus point as 0).
    shift : array_like
        ``(d,)`` one shift, or ``(r, d)`` one per replication, every value in [0, 1).

    Returns
    -------
    numpy.ndarray
        ``(n, d)``, or ``(r, n, d)`` for ``r`` shifts; every value in [0, 1).

    Notes
    -----
    The rotation of Cranley and Patterson [1]_ (Kollig and Keller 2002, Section 4.1). For
    a uniform random shift every shifted point is uniform, whatever the point set; the
    shift-invariant (periodic) discrepancies of the set do not change, which is why
    lattices suit it best.

    References
    ----------
    .. [1] R. Cranley and T. N. L. Patterson, SIAM J. Numer. Anal. 13 (1976), 904-914.

    Examples
    --------
    >>> from lowdisc import cranley_patterson
    >>> cranley_patterson([[0.0, 0.5], [0.75, 0.25]], [0.5, 0.75])
    array([[0.5 , 0.25],
           [0.25, 0.  ]])
    """
    x = _points(points, "points")
    s = _as_shift(shift, x.shape[1])
    if s.ndim == 2:
        check_output_size(s.shape[0], *x.shape, what="shifted replications")
        return _rotate(x[None, :, :], s[:, None, :])
    return _rotate(x, s)


def _points(points, name: str) -> np.ndarray:
    arr = np.asarray(points) if not isinstance(points, (str, bytes)) else points
    if isinstance(arr, np.ndarray) and arr.ndim == 2 and arr.shape[0] == 0 and arr.shape[1]:
        return np.zeros(arr.shape)  # no points: nothing to validate
    return as_points(points, name, closed=True)


def _replication_count(r) -> int:
    return as_int(r, "r", minimum=1, maximum=_MAX_REPLICATIONS)


def random_shifts(points, r: int, *, seed=None) -> np.ndarray:
    """``r`` independent Cranley–Patterson replications of a point set.

    Parameters
    ----------
    points : array_like
        ``(n, d)`` points in [0, 1].
    r : int
        Number of replications, ``r >= 1``.
    seed : None, int, SeedSequence or Generator
        Keys the shifts: shift k is ``random_points(r, d, seed=seed)[k]``.

    Returns
    -------
    numpy.ndarray
        ``(r, n, d)`` in [0, 1); replication k is ``cranley_patterson(points, shift_k)``.

    Notes
    -----
    Shift k in dimension j is a hash of the seed and ``(k, j)``: the first replications
    do not change when more are asked for.

    Examples
    --------
    >>> from lowdisc import hammersley, random_shifts
    >>> x = random_shifts(hammersley(16), 4, seed=0)
    >>> x.shape
    (4, 16, 2)
    >>> bool((random_shifts(hammersley(16), 2, seed=0) == x[:2]).all())
    True
    """
    x = _points(points, "points")
    r = _replication_count(r)
    shifts = random_points(r, x.shape[1], seed=as_seed_sequence(seed))
    check_output_size(r, *x.shape, what="shifted replications")
    return _rotate(x[None, :, :], shifts[:, None, :])


def padded_replications(basis, dims: int, *, seed=None, r: int | None = None) -> np.ndarray:
    """One 2-D basis pattern padded into ``dims`` dimensions, each pair shifted alone.

    Parameters
    ----------
    basis : array_like
        ``(m, 2)`` points in [0, 1]: Hammersley, a Fibonacci lattice, any 2-D set.
    dims : int
        Number of output dimensions, ``dims >= 1``. Dimensions ``2g`` and ``2g + 1`` form
        group g; for odd ``dims`` the last group keeps only its first coordinate.
    seed : None, int, SeedSequence or Generator
        Keys the shifts.
    r : int, optional
        Number of independent replications; when given the result is ``(r, m, dims)``.

    Returns
    -------
    numpy.ndarray
        ``(m, dims)`` (or ``(r, m, dims)``) in [0, 1): columns ``2g, 2g + 1`` are
        ``cranley_patterson(basis, shift_g)``.

    Notes
    -----
    Padded replications sampling (Kollig and Keller 2002, Section 4.2): path generation is
    a sequence of 2-D problems (area sampling, scattering), so each gets a randomly shifted
    replicate of the same small pattern. Every point is uniform, so the estimator is
    unbiased for any basis; the pattern's quality sets the variance. The shift of
    dimension j in replication k is ``random_points(r, dims, seed=seed)[k, j]``, so
    asking for fewer dimensions gives a prefix (odd ``dims`` are a prefix of the next
    even count).

    Examples
    --------
    >>> from lowdisc import hammersley, padded_replications
    >>> x = padded_replications(hammersley(4), 5, seed=0)
    >>> x.shape
    (4, 5)
    >>> bool((padded_replications(hammersley(4), 6, seed=0)[:, :5] == x).all())
    True
    """
    b = _points(basis, "basis")
    if b.shape[1] != 2:
        raise ValueError(
            f"basis must be a 2-D point set of shape (m, 2); got shape {b.shape}. Pad "
            f"higher-dimensional sets with latin_supercube or shift them with random_shifts"
        )
    dims = as_int(dims, "dims", minimum=1, maximum=2**31 - 1)
    reps = 1 if r is None else _replication_count(r)
    check_output_size(reps, b.shape[0], dims, what="padded replications")
    shifts = random_points(reps, dims, seed=as_seed_sequence(seed))
    cols = b[:, np.arange(dims) % 2]
    out = _rotate(cols[None, :, :], shifts[:, None, :])
    return out[0] if r is None else out


# --- Latin supercube sampling -------------------------------------------------------------


@jit
def _fisher_yates(key, p):
    """Permute ``p`` in place by Fisher–Yates with hashed draws (a uniform permutation)."""
    for t in range(p.size - 1, 0, -1):
        u = bounded(hash2(key, t), t + 1)
        p[t], p[u] = p[u], p[t]


def _uniform_permutation(key, n: int) -> np.ndarray:
    """A uniform random permutation of {0..n-1} (the array made here: the kernel
    compiles no allocation)."""
    p = np.arange(n, dtype=np.int64)
    _fisher_yates(np.uint64(key), p)
    return p


def _subkey(key, a: int) -> np.uint64:
    """An independent key for part ``a`` of a randomization (block, shifts, ...)."""
    return hash2_array(key, a)[0]


def _as_blocks(blocks) -> list[np.ndarray]:
    if isinstance(blocks, np.ndarray):
        if blocks.ndim != 3:
            raise ValueError(
                f"blocks must be a sequence of (n, d_i) arrays or one (k, n, d) array; "
                f"got an array of shape {blocks.shape}"
            )
        blocks = list(blocks)
    if not isinstance(blocks, Sequence) or isinstance(blocks, (str, bytes)):
        raise TypeError(
            f"blocks must be a sequence of (n, d_i) arrays; got {type(blocks).__name__}"
        )
    if len(blocks) == 0:
        raise ValueError("blocks must hold at least one block")
    out = [_points(b, f"blocks[{i}]") for i, b in enumerate(blocks)]
    rows = [b.shape[0] for b in out]
    if len(set(rows)) > 1:
        raise ValueError(
            f"every block must have the same number of rows (points); got row counts {rows}"
        )
    return out


def _supercube(blocks: list[np.ndarray], key) -> np.ndarray:
    n = blocks[0].shape[0]
    check_output_size(n, sum(b.shape[1] for b in blocks), what="Latin supercube sample")
    perms = [_uniform_permutation(_subkey(key, i), n) for i in range(len(blocks))]
    return np.concatenate([b[p] for b, p in zip(blocks, perms, strict=True)], axis=1)


def latin_supercube(blocks, *, seed=None) -> np.ndarray:
    """Latin supercube sampling: permute the rows of each block, then concatenate.

    Parameters
    ----------
    blocks : sequence of array_like
        ``k`` point sets of shapes ``(n, d_i)`` with the same ``n`` (or one ``(k, n, d)``
        array), values in [0, 1].
    seed : None, int, SeedSequence or Generator
        Keys the permutations.

    Returns
    -------
    numpy.ndarray
        ``(n, sum(d_i))``: row j is :math:`(a_{1, \\pi_1(j)}, \\ldots, a_{k, \\pi_k(j)})`.

    Notes
    -----
    Owen's Latin supercube sampling [1]_ (Kollig and Keller 2002, Section 5): the
    :math:`\\pi_i` are independent uniform random permutations (Fisher–Yates with hashed
    draws), so any two blocks are paired as in a Latin hypercube while each block keeps
    its own low-dimensional equidistribution. Each block's rows stay the same multiset.
    From deterministic blocks the estimator is not unbiased (each block's own quadrature
    error remains); randomize the blocks first, or use
    :func:`latin_supercube_replications`.

    References
    ----------
    .. [1] A. B. Owen, "Latin supercube sampling for very high-dimensional simulations",
       ACM TOMACS 8(1), 1998, 71-102.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import hammersley, latin_supercube
    >>> h = hammersley(4)
    >>> x = latin_supercube([h, h], seed=0)
    >>> x.shape
    (4, 4)
    >>> bool((np.sort(x[:, 2:], axis=0) == np.sort(h, axis=0)).all())
    True
    """
    return _supercube(_as_blocks(blocks), as_key(seed))


def latin_supercube_replications(blocks, r: int, *, seed=None) -> np.ndarray:
    """Latin supercube sample permuted once, then ``r`` Cranley–Patterson replications.

    Parameters
    ----------
    blocks : sequence of array_like
        As for :func:`latin_supercube`.
    r : int
        Number of replications, ``r >= 1``.
    seed : None, int, SeedSequence or Generator
        Keys the permutations and the shifts (independently).

    Returns
    -------
    numpy.ndarray
        ``(r, n, sum(d_i))`` in [0, 1).

    Notes
    -----
    The paper's Section 5.2: padding the same pattern correlates the odd (and the even)
    dimensions; one initial set of Latin supercube permutations decorrelates them enough
    for the Cranley–Patterson replication scheme, which then makes the estimator unbiased
    with a replication variance estimate.

    Examples
    --------
    >>> from lowdisc import hammersley, latin_supercube_replications
    >>> latin_supercube_replications([hammersley(8)] * 3, 4, seed=0).shape
    (4, 8, 6)
    """
    blocks = _as_blocks(blocks)
    r = _replication_count(r)
    key = as_key(seed)
    x = _supercube(blocks, _subkey(key, 2**32))
    # A non-negative int seed derived from the key keys the shifts independently.
    shifts = random_points(r, x.shape[1], seed=int(_subkey(key, 2**32 + 1) >> np.uint64(1)))
    check_output_size(r, *x.shape, what="shifted replications")
    return _rotate(x[None, :, :], shifts[:, None, :])


# --- digital shifts in base 2 -------------------------------------------------------------


def _words(x: np.ndarray) -> np.ndarray:
    # The first 53 binary digits as an integer; exact for every float in [0, 1) down to
    # 2**-53 (finer digits of tiny values are dropped).
    return (x * _TWO53).astype(np.uint64)


def digital_shift(points, shift) -> np.ndarray:
    """Exclusive-or of the binary digits of points and a shift (a base-2 digital shift).

    Parameters
    ----------
    points : array_like
        ``(n, d)`` points in [0, 1).
    shift : array_like
        ``(d,)`` or ``(r, d)`` in [0, 1).

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` or ``(r, n, d)`` in [0, 1): digit k of coordinate j is
        :math:`a_k \\oplus s_{jk}`.

    Notes
    -----
    The first 53 binary digits are combined. With a uniform random shift every point is
    uniform, and a digital (t, m, s)-net in base 2 stays a digital (t, m, s)-net (the
    shift permutes the elementary intervals of every shape) [1]_.

    References
    ----------
    .. [1] J. Dick and F. Pillichshammer, *Digital Nets and Sequences*, Cambridge, 2010,
       Section 4.4.

    Examples
    --------
    >>> from lowdisc import digital_shift
    >>> digital_shift([[0.25, 0.5]], [0.75, 0.5])  # 0.01 xor 0.11 = 0.10; 0.1 xor 0.1 = 0
    array([[0.5, 0. ]])
    """
    x = _points(points, "points")
    if x.size and x.max() >= 1.0:
        raise ValueError(
            f"points must lie in [0, 1) for a digital shift; the maximum is {float(x.max())!r}"
        )
    s = _as_shift(shift, x.shape[1])
    w = _words(x)
    if s.ndim == 2:
        check_output_size(s.shape[0], *x.shape, what="shifted replications")
        return (w[None, :, :] ^ _words(s)[:, None, :]) / _TWO53
    return (w ^ _words(s)) / _TWO53


def random_digital_shifts(points, r: int, *, seed=None) -> np.ndarray:
    """``r`` independent random digital shifts (base 2) of a point set.

    Parameters
    ----------
    points : array_like
        ``(n, d)`` points in [0, 1).
    r : int
        Number of replications, ``r >= 1``.
    seed : None, int, SeedSequence or Generator
        Keys the shifts (``random_points(r, d, seed=seed)``).

    Returns
    -------
    numpy.ndarray
        ``(r, n, d)`` in [0, 1).

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import hammersley, random_digital_shifts
    >>> x = random_digital_shifts(hammersley(8), 3, seed=1)
    >>> [np.sort((x[k] * 8).astype(int), axis=0)[:, 1].tolist() == list(range(8)) for k in range(3)]
    [True, True, True]
    """
    x = _points(points, "points")
    r = _replication_count(r)
    shifts = random_points(r, x.shape[1], seed=as_seed_sequence(seed))
    return digital_shift(x, shifts)
