"""Writing files so that a failure or a signal loses nothing: the one writer every output
goes through, and the signal handling of runs that write them.

A file is written to a temporary file in its target's folder, flushed and synced to disk,
and only then renamed over the target (a rename within one folder is atomic on POSIX
file systems). Whatever ends the write — a full disk, a file-size limit, an exception, a
signal — the previous file is left untouched and the temporary file is removed; the
error says in words what failed and names the path (:class:`OutputError`).

Output paths are checked before any work starts (:func:`check_output_path`), with one rule
for every command: missing folders are created, but only once the output is about to be
written, so a run that fails on bad input leaves no empty folders; a path whose nearest
existing folder is a file, or where no file can be created, is refused at once; the same
path given for two outputs is refused (:func:`check_distinct`).

A run stopped by a signal keeps what it finished: inside :func:`stop_on_signals`, SIGTERM
(``kill``, ``timeout``, a batch scheduler's time limit) raises :class:`Terminated`, a
``KeyboardInterrupt``, so the code that handles Ctrl-C handles both; inside
:func:`signals_deferred` (saving the result) a signal is only recorded, so a second one
cannot interrupt the save.

Examples
--------
>>> import tempfile, pathlib
>>> from lowdisc.files import atomic_write
>>> target = pathlib.Path(tempfile.mkdtemp()) / "points.csv"
>>> with atomic_write(target, "w") as f:
...     _ = f.write("0.5,0.25\\n")
>>> target.read_text()
'0.5,0.25\\n'
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import signal
import threading
from collections.abc import Iterator
from pathlib import Path

__all__ = ["OutputError", "Signals", "Terminated", "atomic_path", "atomic_write",
           "check_distinct", "check_output_path", "exit_status", "signals_deferred",
           "stop_on_signals", "write_bytes", "write_npy", "write_text"]

#: What each errno means for a file being written, in words.
_REASONS = {
    errno.ENOSPC: "the disk is full",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EFBIG: "the file would exceed the size limit for files (ulimit -f)",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "the file system is read-only",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
    errno.EISDIR: "it is a folder",
    errno.ENOENT: "the folder does not exist",
    errno.ENAMETOOLONG: "the name is too long",
}


class OutputError(OSError):
    """A file could not be written; the message names the path and says why in words.

    ``errno`` is the underlying error's (None for a path refused before any write).
    """

    def __str__(self) -> str:
        return self.strerror


def _error(path, exc: OSError | None = None, reason: str | None = None) -> OutputError:
    code = None if exc is None else exc.errno
    why = reason or _REASONS.get(code) or (exc.strerror if exc else None) or str(exc)
    return OutputError(code, f"cannot write {str(path)!r}: {why}")


def _existing_ancestor(path: Path) -> Path:
    """The nearest folder (or file) above ``path`` that exists."""
    p = path.parent
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_path(path, *, name: str = "--out") -> Path:
    """Check, before any work, that a file can be written at ``path``; return it.

    Parameters
    ----------
    path : str or os.PathLike
        The output file. Folders missing above it are allowed (they are created when the
        file is written).
    name : str
        What the path was given as (an option or argument name), for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    OutputError
        When ``path`` is a folder or another non-regular file, when the nearest existing
        folder above it is a file, or when no file can be created there (read-only or
        virtual file systems, permissions): the message names ``name`` and the path.
    """
    p = Path(os.fspath(path))
    text = os.fspath(path)
    if text.endswith(os.sep) or p.is_dir():
        raise _error(p, reason=f"{name} names a folder; give a file name")
    if p.exists() and not p.is_file():
        raise _error(p, reason=f"{name} names an existing file that is not a regular file")
    top = _existing_ancestor(p)
    if not top.is_dir():
        raise _error(p, reason=f"{str(top)!r} is a file, not a folder")
    # The honest test: create (and remove) a file where the output will go, or where its
    # missing folders will be created.
    try:
        probe = _create_temp(top, ".probe")
    except OSError as exc:
        # ENOENT in a folder that exists: a virtual file system (/proc) that takes no files
        why = "it takes no new files" if exc.errno == errno.ENOENT else (
            _REASONS.get(exc.errno) or exc.strerror)
        raise _error(p, reason=f"no file can be created in {str(top)!r}: {why}") from None
    os.unlink(probe)
    return p


def check_distinct(**paths) -> None:
    """Refuse the same file given for two outputs (keywords: option name -> path or None).

    >>> check_distinct(out="a.exr", stderr="b.exr")
    >>> check_distinct(out="a.exr", stderr="./a.exr")
    Traceback (most recent call last):
    ...
    ValueError: out ('a.exr') and stderr ('./a.exr') name the same file; give each output its
    own path
    """
    seen: dict[Path, tuple[str, str]] = {}
    for key, value in paths.items():
        if value is None:
            continue
        resolved = Path(os.fspath(value)).resolve()
        if resolved in seen:
            other, given = seen[resolved]
            raise ValueError(f"{other} ({given!r}) and {key} ({os.fspath(value)!r}) name the "
                             f"same file; give each output its own path")
        seen[resolved] = key, os.fspath(value)


def _create_temp(folder: Path, suffix: str) -> str:
    """A new empty file in ``folder`` (mode 0o666 less the umask, as ``open`` gives)."""
    for _ in range(100):
        tmp = folder / f".{secrets.token_hex(6)}.tmp{suffix}"
        try:
            fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return str(tmp)
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(folder))


def _sync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_folder(folder: Path) -> None:
    """Make the rename itself durable (not every platform can open a folder)."""
    with contextlib.suppress(OSError):
        _sync(str(folder))


@contextlib.contextmanager
def atomic_path(path) -> Iterator[str]:
    """A temporary path to write ``path``'s content to; renamed over ``path`` on success.

    For writers that take a file name (image libraries, ``numpy.lib.format.open_memmap``):
    the temporary name ends with ``path``'s own suffix, so a writer that picks the format
    from it picks the same one (it starts with a dot, so a reader that skips hidden files
    never takes it for a finished one). Missing folders are created first. On an
    exception (or a signal's ``KeyboardInterrupt``) the temporary file is removed, the old
    ``path`` is untouched, and an ``OSError`` becomes an :class:`OutputError` naming
    ``path``.
    """
    with _replacing(path, Path(os.fspath(path)).suffix) as tmp:
        yield tmp


@contextlib.contextmanager
def _replacing(path, suffix: str) -> Iterator[str]:
    """:func:`atomic_path` with the temporary name ending ``.tmp`` + ``suffix``."""
    target = Path(os.fspath(path))
    folder = target.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = _create_temp(folder, suffix)
    except OSError as exc:
        raise _error(target, exc) from None
    try:
        yield tmp
        _sync(tmp)
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise _error(target, exc) from exc
        raise
    _sync_folder(folder)


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb", *, encoding: str | None = None,
                 newline: str | None = None):
    """Open ``path`` for writing through :func:`atomic_path`: ``with atomic_write(p) as f``.

    ``mode`` is ``"wb"`` or ``"w"`` (text: ``encoding`` defaults to UTF-8).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb'; got {mode!r}")
    if mode == "w" and encoding is None:
        encoding = "utf-8"
    # no suffix of the target's: a glob for finished files ("*.json") never matches it
    with _replacing(path, "") as tmp, open(tmp, mode, encoding=encoding, newline=newline) as f:
        yield f
        f.flush()


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_write(path, "wb") as f:
        f.write(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    with atomic_write(path, "w") as f:
        f.write(text)
    return Path(path)


class _Writes:
    """Only a file's ``write``: numpy then hands it the data in chunks."""

    def __init__(self, f) -> None:
        self.write = f.write


def write_npy(path, array) -> Path:
    """Write ``array`` as a ``.npy`` file atomically; return the path.

    numpy writes a real file with ``tofile``, whose short write (a full disk, a size limit)
    fails as "N requested and M written", without a reason; given only the file's
    ``write``, numpy writes the data in chunks of a few MiB through it, and a failure is
    the operating system's error, which :class:`OutputError` puts in words.
    """
    import numpy as np

    with atomic_write(path, "wb") as f:
        np.save(_Writes(f), np.asarray(array), allow_pickle=False)
    return Path(path)


# --- runs stopped by a signal ---------------------------------------------------------------

_STOPPING = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's ``KeyboardInterrupt`` (inside :func:`stop_on_signals`)."""

    signum = signal.SIGTERM


class Signals:
    """The stopping signals a block received, in order (``received``); ``last`` or None."""

    def __init__(self) -> None:
        self.received: list[int] = []

    @property
    def last(self) -> int | None:
        return self.received[-1] if self.received else None


def exit_status(signum: int | KeyboardInterrupt | None) -> int:
    """The shell's exit status for a run ended by ``signum``: 128 + its number (SIGINT 130,
    SIGTERM 143), or 1 without one. A ``KeyboardInterrupt`` stands for its signal
    (:class:`Terminated` for SIGTERM, any other for SIGINT)."""
    if isinstance(signum, KeyboardInterrupt):
        signum = getattr(signum, "signum", signal.SIGINT)
    return 1 if signum is None else 128 + int(signum)


@contextlib.contextmanager
def _handlers(handler, *, then=None):
    if threading.current_thread() is not threading.main_thread():
        yield  # Python delivers signals to the main thread only: nothing to change here
        return
    before = {s: signal.signal(s, handler) for s in _STOPPING}
    try:
        yield
    finally:
        for s, h in before.items():
            signal.signal(s, h if then is None else then)


@contextlib.contextmanager
def stop_on_signals(*, program: bool = False) -> Iterator[Signals]:
    """Within the block, SIGINT raises ``KeyboardInterrupt`` and SIGTERM :class:`Terminated`
    (a ``KeyboardInterrupt`` too); the :class:`Signals` yielded records which came.

    With ``program=True`` (the block is a console script's whole run) both signals are
    ignored after the block instead of getting their earlier handlers back: the run is over
    and its files are written, and a signal sent as it exits (a second Ctrl-C just after
    the image is saved) must not turn its exit status into a kill. The handlers are
    replaced in one step each, so no signal finds the default handler in between.

    >>> import os, signal
    >>> with stop_on_signals() as got:
    ...     try:
    ...         os.kill(os.getpid(), signal.SIGTERM)
    ...     except Terminated:
    ...         print("stopped")
    stopped
    >>> got.last == signal.SIGTERM
    True
    """
    got = Signals()

    def handler(signum, frame):
        got.received.append(signum)
        raise (Terminated if signum == signal.SIGTERM else KeyboardInterrupt)()

    with _handlers(handler, then=signal.SIG_IGN if program else None):
        yield got


@contextlib.contextmanager
def signals_deferred(got: Signals | None = None) -> Iterator[Signals]:
    """Within the block, SIGINT and SIGTERM are only recorded (in ``got``, or a new
    :class:`Signals`), so the block — saving a result — runs to its end."""
    got = Signals() if got is None else got

    def handler(signum, frame):
        got.received.append(signum)

    with _handlers(handler):
        yield got
