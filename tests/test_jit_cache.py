"""lowdisc._jit: the disk cache follows every edit to lowdisc, and helpers have no Python entry."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lowdisc
from lowdisc import _jit


def test_kernels_are_stamped_with_the_whole_package():
    lowdisc.radical_inverse(np.arange(4), 3, perm=[0, 2, 1])  # its kernel, compiled or loaded
    from lowdisc import _radical

    locator = _radical.radical_inverse_points._cache._impl.locator
    assert type(locator).__name__ == "_PackageStampLocator"
    assert locator.get_source_stamp()[1] == _jit.package_stamp()


def test_the_stamp_is_a_digest_of_every_module(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("A = 1\n")
    (tmp_path / "sub" / "b.py").write_text("B = 1\n")
    (tmp_path / "notes.txt").write_text("not a module\n")
    monkeypatch.setattr(_jit, "_PACKAGE", tmp_path)
    first = _jit.package_stamp()
    (tmp_path / "notes.txt").write_text("changed\n")
    assert _jit.package_stamp() == first
    (tmp_path / "sub" / "b.py").write_text("B = 2\n")  # a module of a subpackage
    changed = _jit.package_stamp()
    assert changed != first
    (tmp_path / "sub" / "b.py").write_text("B = 1\n")  # back as it was: the same digest
    assert _jit.package_stamp() == first


_CALL = """
import json, lowdisc
print(json.dumps(lowdisc.radical_inverse([1, 2, 3, 4], 3, perm=[0, 2, 1]).tolist()))
"""


def test_an_edit_to_a_callees_module_compiles_the_kernel_again(tmp_path):
    """The permuted radical inverse's kernel is in _radical.py, its digit permutation in
    _radical_digits.py. With the permutation edited to the identity (and _radical.py
    untouched), a warm cache must not serve the old code: the values become the plain
    radical inverse's."""
    copy = tmp_path / "src" / "lowdisc"
    shutil.copytree(Path(lowdisc.__file__).parent, copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(copy.parent), NUMBA_CACHE_DIR=str(tmp_path / "c"))

    def run():
        done = subprocess.run([sys.executable, "-c", _CALL], env=env, cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    permuted = run()
    np.testing.assert_allclose(permuted, [2 / 3, 1 / 3, 2 / 9, 8 / 9])
    digits = copy / "_radical_digits.py"
    text = digits.read_text()
    table = "return lambda digits, j, b, a, pk, scratch: digits.table[digits.offs[j] + a]"
    assert table in text  # the edit below must land
    digits.write_text(text.replace(table, "return lambda digits, j, b, a, pk, scratch: a"))
    np.testing.assert_allclose(run(), [1 / 3, 2 / 3, 1 / 9, 4 / 9])


def test_a_helper_has_no_python_entry_point():
    """Helpers are compiled without CPython wrappers (rule 5 of lowdisc._jit): Python gets
    a TypeError naming the helper, never a half-built call."""
    from lowdisc import _radical

    with pytest.raises(TypeError, match=r"^tail is a helper of lowdisc's kernels"):
        _radical.tail(0, 3, 1, None, 0, np.zeros(64, np.int64))
