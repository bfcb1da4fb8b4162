"""The environment every hardening test runs its calls in (tests/test_hardening.py and
tests/bdpt/test_bdpt_hardening.py).

The library believes 1 GiB is available and the address space is capped a few GiB above
what the process uses, so a request that escapes the size checks fails as a MemoryError
instead of exhausting the machine; each call runs under a hang guard, and a complex
number silently cast to real (numpy's ComplexWarning) is an error.
"""

from __future__ import annotations

import contextlib
import io
import os
import resource
import signal
import warnings

import numpy as np
import pytest

import lowdisc._validate as validate

GIB = 2**30
HANG_SECONDS = 30  # a guard against hangs in Python code, far above any call here


def _vm_size() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise OSError("no VmSize")


@pytest.fixture(autouse=True, scope="module")
def bounded_memory():
    """The library sees 1 GiB available; the process may grow by at most 4 GiB more.

    Autouse in every test module that imports it."""
    mp = pytest.MonkeyPatch()
    mp.setattr(validate, "_available_memory", lambda: GIB)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = _vm_size() + 4 * GIB
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        mp.undo()


class Hang(Exception):
    """A call ran for longer than the hang guard."""


def _alarm(signum, frame):
    raise Hang("the call did not return within its time guard")


@contextlib.contextmanager
def guarded(seconds: int = HANG_SECONDS, ignore: tuple = ()):
    """Run the block under a hang guard of ``seconds``, with ComplexWarning an error and
    the warning categories in ``ignore`` silenced."""
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            for category in ignore:
                warnings.simplefilter("ignore", category)
            yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def run_command_line(where, thunk):
    """``thunk()`` (a command line's ``main``, returning its exit status) run in the
    directory ``where`` with stdout and stderr captured; returns ``(status, stderr)``."""
    cwd = os.getcwd()
    os.chdir(where)
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = thunk()
    finally:
        os.chdir(cwd)
    return code, err.getvalue()


def assert_clean_exit(code, err: str) -> None:
    """Exit status 0, or 2 with a message and no traceback."""
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.strip(), "a failure must say why"
