"""lowdisc.files: a failed write leaves the old file, and bad output paths fail before work."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from lowdisc.files import (
    OutputError,
    atomic_path,
    atomic_write,
    check_distinct,
    check_output_path,
    write_bytes,
    write_text,
)


def _leftovers(folder: Path, keep: str) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != keep)


def test_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "x.txt"
    write_text(target, "first\n")
    write_text(target, "second\n")
    assert target.read_text() == "second\n"
    assert _leftovers(target.parent, "x.txt") == []
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


def test_an_existing_files_mode_is_kept(tmp_path):
    target = tmp_path / "x.bin"
    write_bytes(target, b"a")
    target.chmod(0o600)
    write_bytes(target, b"b")
    assert stat.S_IMODE(target.stat().st_mode) == 0o600 and target.read_bytes() == b"b"


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_an_interrupted_write_keeps_the_old_file(tmp_path, error):
    target = tmp_path / "x.csv"
    write_text(target, "good\n")
    with pytest.raises(error), atomic_write(target, "w") as f:
        f.write("partial")
        raise error()
    assert target.read_text() == "good\n"
    assert _leftovers(tmp_path, "x.csv") == []


def test_atomic_path_keeps_the_suffix_for_writers_that_pick_a_format_by_it(tmp_path):
    target = tmp_path / "x.npy"
    with atomic_path(target) as tmp:
        assert tmp.endswith(".npy") and Path(tmp).parent == tmp_path
        np.save(tmp, np.arange(3))
    assert np.load(target).tolist() == [0, 1, 2]


_UNDER_LIMIT = textwrap.dedent("""
    import resource, sys
    from lowdisc.files import OutputError, write_bytes
    resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))
    try:
        write_bytes(sys.argv[1], b"x" * 1_000_000)
    except OutputError as exc:
        print(exc, file=sys.stderr)
        sys.exit(1)
""")


def test_a_file_size_limit_keeps_the_previous_file_byte_for_byte(tmp_path):
    target = tmp_path / "keep.bin"
    good = os.urandom(200_000)
    target.write_bytes(good)
    done = subprocess.run([sys.executable, "-c", _UNDER_LIMIT, str(target)],
                          capture_output=True, text=True)
    assert done.returncode == 1
    assert str(target) in done.stderr and "size limit" in done.stderr
    assert target.read_bytes() == good
    assert _leftovers(tmp_path, "keep.bin") == []


def test_output_paths_are_checked_before_work(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output_path(afile / "x.png")
    with pytest.raises(OutputError, match="--out names a folder"):
        check_output_path(tmp_path)
    with pytest.raises(OutputError, match="names a folder"):
        check_output_path(str(tmp_path / "new") + os.sep)
    with pytest.raises(OutputError, match="'/proc'"):
        check_output_path("/proc/x.exr")
    with pytest.raises(OutputError, match="--stderr names an existing file that is not"):
        check_output_path("/dev/null", name="--stderr")
    # missing folders are allowed, and not created by the check
    assert check_output_path(tmp_path / "a" / "b" / "x.exr") == tmp_path / "a" / "b" / "x.exr"
    assert not (tmp_path / "a").exists()
    assert _leftovers(tmp_path, "afile") == []


def test_the_same_path_twice_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    check_distinct(out="a.exr", stderr=None, report="b.exr")
    with pytest.raises(ValueError, match=r"out \('a.exr'\) and stderr \(.*\) name the same file"):
        check_distinct(out="a.exr", stderr=str(tmp_path / "a.exr"))


def test_a_missing_folder_is_created_only_when_the_file_is_written(tmp_path):
    target = tmp_path / "a" / "b" / "x.txt"
    write_text(target, "ok")
    assert target.read_text() == "ok"


def test_mode_is_checked():
    with pytest.raises(ValueError, match="mode must be 'w' or 'wb'; got 'a'"), \
            atomic_write("x", "a"):
        pass
