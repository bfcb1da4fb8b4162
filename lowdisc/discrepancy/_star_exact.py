"""The exact star discrepancy of one point set, shared by :func:`star`,
:func:`star_bounds` and :func:`star_prefixes`, and their budgets."""

from __future__ import annotations

import math
import time

import numpy as np

from . import _star_kernels as K
from ._star_branch import branch, corner_grids

# A computation is stopped once past twice its budget, or its budget plus this many
# seconds if longer: the estimate is rough, so only a gross miss stops it.
GRACE = 10.0


def deadline_of(start: float, budget: float) -> float | None:
    """When a computation started at ``start`` (:func:`time.monotonic`) with ``budget``
    seconds is stopped; ``None`` for no limit."""
    return None if math.isinf(budget) else start + max(2 * budget, budget + GRACE)


class OverBudget(ValueError):
    """:func:`star` refused, or gave up: the work does not fit its budget (the command
    line then prints :func:`star_bounds` instead). ``estimate``: the estimated seconds."""

    def __init__(self, message: str, estimate: float) -> None:
        super().__init__(message)
        self.estimate = estimate


class Budget:
    """The time budget of one exact computation of ``estimate`` seconds: refused before it
    starts when the estimate is over ``budget`` (:class:`OverBudget` with ``refusal``), and
    stopped at :attr:`deadline` (:func:`deadline_of`) when it runs far past it."""

    def __init__(self, estimate: float, budget: float, refusal: str) -> None:
        if estimate > budget:
            raise OverBudget(refusal, estimate)
        self.estimate, self.budget = estimate, budget
        self.start = time.monotonic()
        self.deadline = deadline_of(self.start, budget)

    def exceeded(self, what: str, advice: str) -> OverBudget:
        """The error for ``what`` stopped at the deadline, ``advice`` after its numbers."""
        return OverBudget(
            f"{what} stopped after {fmt_seconds(time.monotonic() - self.start)}, past its "
            f"budget of {self.budget:g} s (estimated {fmt_seconds(self.estimate)}){advice}",
            self.estimate)


def check_budget(budget, name: str = "budget") -> float:
    """``budget`` as a positive float (``math.inf`` allowed: no limit)."""
    if isinstance(budget, (bool, np.bool_)) or not isinstance(budget, (int, float, np.number)):
        raise TypeError(f"{name} must be a positive number of seconds; got {budget!r} of type "
                        f"{type(budget).__name__}")
    budget = float(budget)
    if not budget > 0:  # NaN too
        raise ValueError(f"{name} must be a positive number of seconds (math.inf for no "
                         f"limit); got {budget}")
    return budget


def fmt_seconds(s: float) -> str:
    for unit, size, upto in (("s", 1, 120), ("minutes", 60, 7200), ("hours", 3600, 172800),
                             ("days", 86400, 730 * 86400), ("years", 365.25 * 86400, math.inf)):
        if s < upto:
            v = s / size
            return f"{v:.3g} {unit}" if v < 1000 else f"{v:,.0f} {unit}"
    return f"{s:g} s"  # inf, nan


def projection_floor(x: np.ndarray):
    """The largest exact star discrepancy of a one-dimensional projection of ``x``, a lower
    bound of its own: ``(value, coordinate, corner, closed)`` (the box
    ``[0, corner]`` or ``[0, corner)`` in that coordinate, the whole range in the
    others)."""
    n, d = x.shape
    best = (-1.0, 0, 1.0, False)
    i = np.arange(n)
    for k in range(d):
        xs = np.sort(x[:, k])
        closed = (i + 1) / n - xs  # [0, x_(i)] holds at least i + 1 points
        open_ = xs - i / n  # [0, x_(i)) holds at most i
        a, b = int(np.argmax(closed)), int(np.argmax(open_))
        for v, c, cl in ((closed[a], xs[a], True), (open_[b], xs[b], False)):
            if v > best[0]:
                best = (float(v), k, float(c), cl)
    return best


def local_discrepancy(x: np.ndarray, corner, closed: bool) -> float:
    """The local discrepancy of the box ``[0, corner]`` (``closed``) or ``[0, corner)``:
    ``count / n - V`` or ``V - count / n``, the volume a product in coordinate order."""
    corner = np.asarray(corner, dtype=np.float64)
    n = x.shape[0]
    v = 1.0
    for a in corner:
        v *= float(a)
    if closed:
        return int(np.count_nonzero(np.all(x <= corner, axis=1))) / n - v
    return v - int(np.count_nonzero(np.all(x < corner, axis=1))) / n


def exact_star(x: np.ndarray, *, deadline: float | None = None, box: bool = False,
               floor: float = 0.0, hint=None):
    """The exact star discrepancy of ``x`` (n, d): ``(value, corner, closed, brackets)``,
    where the box ``[0, corner]`` (``closed``) or ``[0, corner)`` realizes it (``corner``
    is ``None`` for d = 2 unless ``box``), and ``brackets`` counts the branch and bound's
    work; ``None`` instead when ``deadline`` passed first. ``floor`` is a lower bound
    of the value, ``hint`` a box known to reach ``(value, corner, closed)``: the search
    need not look below either."""
    n, d = x.shape
    if d == 1:
        v, _, c, closed = projection_floor(x)
        return max(0.0, v), (np.array([c]) if v > 0 else np.ones(1)), closed, 0
    if d == 2 and not box:
        return float(K.star2d(x)), None, False, 0
    value, k, c, closed = projection_floor(x)
    known = np.ones(d)
    known[k] = c
    known = (value, known, closed)
    if hint is not None and hint[0] > known[0]:
        known = hint
    start = max(known[0], floor)
    grids = corner_grids(x)
    # delta- first: for low-discrepancy sets its maximum is usually the larger, and
    # delta+ then searches only above it
    minus = branch(grids, False, start, 0.0, deadline=deadline)
    if not minus.complete:
        return None
    plus = branch(grids, True, max(start, minus.value), 0.0, deadline=deadline)
    if not plus.complete:
        return None
    brackets = minus.nodes + plus.nodes
    G = grids[1]
    for half, is_closed in ((plus, False), (minus, True)):
        if half.corner is not None and half.value >= max(plus.value, minus.value):
            return half.value, G[np.arange(d), half.corner], is_closed, brackets
    if floor > known[0]:
        # nothing above a floor that no box reached: the floor was the rounding's
        return exact_star(x, deadline=deadline, box=box, hint=hint)
    return known[0], known[1], known[2], brackets
