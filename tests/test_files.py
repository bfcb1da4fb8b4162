"""lowdisc.files: a failed write leaves the old file, and bad output paths fail before work."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from lowdisc.files import (
    OutputError,
    Terminated,
    atomic_path,
    atomic_write,
    check_distinct,
    check_output_path,
    exit_status,
    signals_deferred,
    stop_on_signals,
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


def test_stop_on_signals_raises_records_and_restores():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with stop_on_signals() as got:
        with pytest.raises(Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert got.received == [signal.SIGTERM, signal.SIGINT] and got.last == signal.SIGINT
    assert {s: signal.getsignal(s) for s in before} == before
    assert exit_status(Terminated()) == 143 and exit_status(KeyboardInterrupt()) == 130


def test_signals_deferred_lets_the_block_finish():
    with stop_on_signals() as got:
        with signals_deferred(got):
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGTERM)
            finished = True
    assert finished and sorted(got.received) == [signal.SIGINT, signal.SIGTERM]


_AFTER_PROGRAM = """
import os, signal, sys
from lowdisc.files import stop_on_signals

with stop_on_signals(program=True):
    pass
os.kill(os.getpid(), signal.SIGINT)
os.kill(os.getpid(), signal.SIGTERM)
print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN, "still here")
sys.exit(3)
"""


def test_a_program_ignores_signals_once_its_run_is_over():
    """A console script's run is over when its block ends: a signal sent as it exits (a
    second Ctrl-C just after the image is written) neither kills it nor changes its
    status (3 here)."""
    done = subprocess.run([sys.executable, "-c", _AFTER_PROGRAM], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 3, done.stderr
    assert done.stdout.strip() == "True still here" and "Traceback" not in done.stderr
