"""The dimension layout: which sampler coordinate drives which random decision.

Kollig and Keller (2002), Sec. 3.1: "the first four dimensions are used to determine the
first point of each subpath, the next four for the first scattering events and so on",
because the points at the start of a subpath matter most and the first dimensions of a
low-discrepancy set are its best. Every decision is a 2-D subproblem (area sampling or
direction sampling) and gets its own pair, so padded and Latin-supercube samplers
(which randomise 2-D groups independently) see exactly one decision per group:

==========  ===============================================  ======================
depth       eye subpath z                                    light subpath y
==========  ===============================================  ======================
0           film point in the pixel (gives z1): dims 0, 1    point y0 on a light: 2, 3
1           scattering at z1: dims 4, 5                      emission at y0: 6, 7
d >= 1      scattering at z_d: dims 4d, 4d + 1               y_{d-1}: 4d + 2, 4d + 3
==========  ===============================================  ======================

Discrete choices share their decision's pair: the first coordinate of the light point
first picks the light, then is rescaled to [0, 1) within the light's share and reused on
it; a dielectric's reflect-or-refract choice is its pair's first coordinate (its
direction is then fixed). A path of length k <= kmax needs eye decisions at depths
0 .. kmax - 1 and light decisions at depths 0 .. kmax - 1, so a render asks the sampler for
:func:`dims_needed` = 4 kmax coordinates per sample.
"""

from __future__ import annotations

from ._jit import jit

__all__ = ["dims_needed", "eye_pair", "layout", "light_pair"]


@jit(inline="always")
def eye_pair(depth):
    """First of the two dims deciding the eye subpath at ``depth`` (0: the film point,
    d >= 1: the scattering at z_d)."""
    return 4 * depth


@jit(inline="always")
def light_pair(depth):
    """First of the two dims deciding the light subpath at ``depth`` (0: the point y0,
    d >= 1: the direction leaving y_{d-1})."""
    return 4 * depth + 2


def dims_needed(kmax: int) -> int:
    """Sampler dimensions a render with maximum path length ``kmax`` uses (4 kmax).

    Examples
    --------
    >>> dims_needed(6)
    24
    """
    return 4 * int(kmax)


def layout(kmax: int) -> list[tuple[str, tuple[int, int]]]:
    """Every decision of a sample with maximum path length ``kmax`` and its two dims.

    Examples
    --------
    >>> for name, dims in layout(2):
    ...     print(f"{name:32s} {dims}")
    eye: film point in the pixel     (0, 1)
    light: point on a light          (2, 3)
    eye: scattering at z1            (4, 5)
    light: emission at y0            (6, 7)
    """
    out = []
    for depth in range(int(kmax)):
        e, lt = int(eye_pair(depth)), int(light_pair(depth))
        if depth == 0:
            out.append(("eye: film point in the pixel", (e, e + 1)))
            out.append(("light: point on a light", (lt, lt + 1)))
        else:
            out.append((f"eye: scattering at z{depth}", (e, e + 1)))
            what = "emission at y0" if depth == 1 else f"scattering at y{depth - 1}"
            out.append((f"light: {what}", (lt, lt + 1)))
    return out
