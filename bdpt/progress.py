"""Progress of long runs: a bar on a terminal, plain lines in a log.

A tqdm bar redraws itself with carriage returns many times a second, which a terminal
shows as one line and a log file keeps as thousands of frames. So :class:`Progress` draws
the bar only when standard error is a terminal; otherwise it writes a plain line at the
start, at most every ``interval`` seconds (10 by default) after it, and one at the end.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


def _count(x: float) -> str:
    for unit, size in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if x >= size:
            return f"{x / size:.1f}{unit}"
    return f"{x:.0f}"


class Progress:
    """Report ``done`` of ``total`` units of work on standard error.

    Parameters
    ----------
    total : int
        The units of work in all.
    desc : str
        What is being done (the line's or the bar's label).
    unit : str
        The unit's name ("sample", "task").
    enabled : bool
        False reports nothing (``--quiet``).
    interval : float
        Seconds between plain lines, when standard error is not a terminal.
    stream : file, optional
        Where to report (default ``sys.stderr``).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with Progress(2000, "render", "sample", stream=out) as p:
    ...     p.update(500)
    ...     p.update(1500)
    >>> for line in out.getvalue().splitlines():
    ...     print(line.split(" in ")[0])
    render: 0/2.0k samples (0%)
    render: 2.0k/2.0k samples (100%)
    """

    def __init__(self, total: int, desc: str, unit: str, *, enabled: bool = True,
                 interval: float = 10.0, stream=None) -> None:
        self.total, self.desc, self.unit = int(total), desc, unit
        self.interval = float(interval)
        self.stream = sys.stderr if stream is None else stream
        self.done = 0
        self._start = self._last = time.monotonic()
        self._bar = None
        self._reported = None  # the count the last plain line gave
        self.enabled = bool(enabled) and self.total > 0
        if self.enabled and _is_terminal(self.stream):
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=desc, unit=unit, unit_scale=True,
                             mininterval=0.5, file=self.stream)
        elif self.enabled:
            self._line()  # a log shows when the work started

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: int = 1) -> None:
        """``n`` more units are done."""
        self.done += int(n)
        if self._bar is not None:
            self._bar.update(n)
        elif self.enabled and time.monotonic() - self._last >= self.interval:
            self._line()

    def write(self, message: str) -> None:
        """A message on a line of its own (above the bar on a terminal)."""
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            print(message, file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar, or write the last line."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.enabled and self.done != self._reported:
            self._line()
        self.enabled = False

    def _line(self) -> None:
        now = time.monotonic()
        share = 100.0 * self.done / self.total
        print(f"{self.desc}: {_count(self.done)}/{_count(self.total)} {self.unit}s "
              f"({share:.0f}%) in {now - self._start:.0f} s", file=self.stream, flush=True)
        self._last = now
        self._reported = self.done


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
