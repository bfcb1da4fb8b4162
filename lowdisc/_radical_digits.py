"""Digit permutations of the radical-inverse kernels, one compiled specialisation each.

A kernel of :mod:`lowdisc._radical` takes its permutation as an argument ``digits`` whose
*type* says which permutation it is:

``None``
    No permutation: plain radical inverses, in :func:`lowdisc._radical.direct_rows`.
:class:`TableDigits`
    A table per dimension (Faure's, or a user's), or the identity (plain radical
    inverses in the block-table kernels, :func:`identity_digits`).
:class:`FaureDigits`
    Faure's permutations, from tables for the leading bases and evaluated by the
    recursion for the bases whose tables would be too large to keep.
:class:`HashedDigits`
    An independent keyed pseudo-random permutation per (dimension, digit position):
    Kensler's hashed permutation, which needs no memory.

The primitives below are overloaded on that type, so Numba compiles every kernel once
per permutation it is called with, and each specialisation holds that permutation's code
alone (rule 3 of :mod:`lowdisc._jit`): a Faure-scrambled Halton set never compiles the
hashed permutation (about 0.6 s of LLVM time on its own). The type is fixed per mode, so
each kernel has one signature per mode.

Plain sets hand :func:`~lowdisc._radical.block_tables` (which builds the tables the rows
are read from; :func:`~lowdisc._radical.table_rows` takes no permutation at all) the
identity as a table, so a plain set after a Faure-scrambled one (the README's first lines)
compiles nothing new: the permutation is read only to build the tables and to carry from
one block to the next. The direct kernel permutes every coordinate it writes, and a
lookup there cost 20 % at d = 5000 (a branch on a negative offset, as the identity,
3.5x), so it is given ``None``, compiled only when some column has no table.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from ._hash import hash3, permute
from ._jit import jit

__all__ = ["FaureDigits", "HashedDigits", "TableDigits", "faure_at", "identity_digits",
           "moves_zero", "permute_digit", "position_key", "sigma"]

# Options of the bodies the overloads compile (lowdisc._jit's, less the cache: they are
# compiled into their callers, which are cached).
_OVERLOAD_JIT = dict(error_model="numpy", nogil=True)


class TableDigits(NamedTuple):
    """Column j's digits are permuted by ``table[offs[j]:offs[j] + b]``, the same table at
    every digit position (Faure's, a user's, or for plain radical inverses the identity
    :func:`identity_digits`). Both arrays are read-only int64 (one signature for every
    caller): plain and Faure-scrambled Halton sets share the compiled block-table kernels,
    so a process that asks for both compiles them once."""

    table: np.ndarray
    offs: np.ndarray


class FaureDigits(NamedTuple):
    """Faure's permutations: column j's is ``table[offs[j]:offs[j] + b]`` or, where
    ``offs[j] < 0`` (bases past the table budget), evaluated by the recursion."""

    table: np.ndarray
    offs: np.ndarray


def identity_digits(d: int, max_base: int) -> TableDigits:
    """No permutation as a :class:`TableDigits`: ``arange(max_base)`` for every one of
    ``d`` columns, read-only (the block-table kernels' type for plain sets; see the
    module docstring)."""
    table, offs = np.arange(max_base, dtype=np.int64), np.zeros(d, np.int64)
    table.setflags(write=False)
    offs.setflags(write=False)
    return TableDigits(table, offs)


class HashedDigits(NamedTuple):
    """Digit position k of column j is permuted by Kensler's permutation keyed by
    ``hash3(key, dims[j], k)``; ``dims[j]`` is the column's sequence dimension, so a
    column's values do not depend on which other columns are asked for."""

    key: np.uint64
    dims: np.ndarray


def _is(digits, cls) -> bool:
    return isinstance(digits, types.BaseNamedTuple) and digits.instance_class is cls


@jit(python=False)
def faure_at(b, x, scratch):
    """Faure's permutation of {0..b-1} at ``x``, by unwinding its recursive definition
    (``scratch[:62]`` holds the path down)."""
    depth = 0
    y = -1
    while b > 1:
        if b % 2 == 0:
            h = b // 2
            bit = 1 if x >= h else 0
            x -= bit * h
            scratch[depth] = 2 * bit
            b = h
        else:
            c = (b - 1) // 2
            if x == c:
                y = c
                break
            if x > c:
                x -= 1
            scratch[depth] = 2 * c + 1
            b -= 1
        depth += 1
    if y < 0:
        y = 0
    for s in range(depth - 1, -1, -1):
        r = scratch[s]
        if r % 2 == 0:
            y = 2 * y + r // 2
        else:
            c = r // 2
            if y >= c:
                y += 1
    return y


@jit(python=False)
def hashed_digit(a, b, pk):
    """Kensler's permutation keyed by ``pk`` at ``a`` (called, not inlined: its loop is
    long, and Numba's inliner mishandles it inside an inlined overload)."""
    return permute(a, b, pk)


@jit(python=False)
def hashed_key(key, dim, k):
    """``hash3(key, dim, k)``, called rather than inlined: the hashed kernels derive a
    position's key in several places, and each inlined copy of the hash is compiled
    again."""
    return hash3(key, dim, k)


def position_key(digits, j, k):
    """The key of digit position ``k`` of column ``j`` (uint64; 0 unless hashed): derived
    once, then handed to :func:`permute_digit` for every digit at that position."""
    raise NotImplementedError("typed by its overload, called from kernels only")


def permute_digit(digits, j, b, a, pk, scratch):
    """sigma(a) for column ``j`` in base ``b``, ``pk`` its position's key."""
    raise NotImplementedError("typed by its overload, called from kernels only")


def moves_zero(digits, j):
    """Whether column j's permutation can map the digit 0 elsewhere (then the leading
    zero digits of an index contribute a tail)."""
    raise NotImplementedError("typed by its overload, called from kernels only")


@overload(position_key, inline="always", jit_options=_OVERLOAD_JIT)
def _position_key(digits, j, k):
    if _is(digits, HashedDigits):
        return lambda digits, j, k: hashed_key(digits.key, digits.dims[j], k)
    return lambda digits, j, k: np.uint64(0)


@overload(permute_digit, inline="always", jit_options=_OVERLOAD_JIT)
def _permute_digit(digits, j, b, a, pk, scratch):
    if _is(digits, HashedDigits):
        return lambda digits, j, b, a, pk, scratch: hashed_digit(a, b, pk)
    if _is(digits, TableDigits):
        return lambda digits, j, b, a, pk, scratch: digits.table[digits.offs[j] + a]
    if _is(digits, FaureDigits):
        def faure_digit(digits, j, b, a, pk, scratch):
            off = digits.offs[j]
            if off >= 0:
                return digits.table[off + a]
            return faure_at(b, a, scratch)
        return faure_digit
    if isinstance(digits, types.NoneType):
        return lambda digits, j, b, a, pk, scratch: a
    return None


@overload(moves_zero, inline="always", jit_options=_OVERLOAD_JIT)
def _moves_zero(digits, j):
    if _is(digits, HashedDigits):
        return lambda digits, j: True
    if _is(digits, TableDigits):
        return lambda digits, j: digits.table[digits.offs[j]] != 0
    if _is(digits, FaureDigits):
        return lambda digits, j: False  # Faure's permutations fix 0
    if isinstance(digits, types.NoneType):
        return lambda digits, j: False
    return None


@jit(inline="always")
def sigma(digits, j, b, a, k, scratch):
    """The permuted digit ``a`` at position ``k`` of column ``j``."""
    return permute_digit(digits, j, b, a, position_key(digits, j, k), scratch)
