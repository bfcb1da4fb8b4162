"""The generation kernels give, bit for bit, what they gave before their restructuring.

The stored arrays (``tests/fixtures/generation.npz``) were produced by the earlier kernels;
how each is made is in ``tests/fixtures/generation.py``. Exact equality, not a tolerance:
every one of these values is a deterministic function of its indices and seed.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    "generation_fixtures", Path(__file__).parent / "fixtures" / "generation.py")
fixtures = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(fixtures)

with np.load(fixtures.PATH) as _stored:
    STORED = dict(_stored)


def test_every_case_is_stored():
    assert sorted(STORED) == sorted(fixtures.CASES)


@pytest.mark.parametrize("name", sorted(fixtures.CASES))
def test_bit_identical(name):
    got = np.asarray(fixtures.CASES[name]())
    want = STORED[name]
    assert got.dtype == want.dtype and got.shape == want.shape
    # compared as bytes: equal floats, and the same signed zeros and NaN payloads
    as_bytes = [np.ascontiguousarray(a).view(np.uint8) for a in (got, want)]
    np.testing.assert_array_equal(*as_bytes)
