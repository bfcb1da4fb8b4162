"""One file per finished task, written atomically and checksummed.

Layout under the store's root::

    <kind>/<key>.json   the record: task, result, timing, array manifest, checksum
    <kind>/<key>.npz    the task's arrays (images), when it has any
    corrupt/            records that failed their checksum, moved aside for inspection

A record is written last (temp file + :func:`os.replace`), after its arrays, so a reader
never sees a record whose arrays are missing; a process killed mid-write leaves at most a
temp file, which is ignored. A record whose checksum (or whose arrays' checksum) does not
match is reported as corrupt, moved aside and treated as missing, so it is recomputed and
never silently used.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import warnings
from pathlib import Path

import numpy as np

from lowdisc.files import write_bytes

from .grid import Task, canonical_json

__all__ = ["ResultStore", "CorruptRecordWarning", "CorruptRecordError"]


class CorruptRecordWarning(UserWarning):
    """A stored record failed its checksum; it was moved aside and will be recomputed."""


class CorruptRecordError(ValueError):
    """A stored record failed its checksum (raised by :meth:`ResultStore.load`)."""


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class ResultStore:
    """Finished task results under a directory, one record per task key.

    Examples
    --------
    >>> import tempfile
    >>> store = ResultStore(tempfile.mkdtemp())
    >>> task = Task("integral", {"n": 4}, label="n4")
    >>> store.save(task, {"error": 0.25}, timing={"seconds": 0.1})
    >>> store.load(task)["result"]
    {'error': 0.25}
    >>> task.key in store
    True
    """

    def __init__(self, root):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    def _paths(self, kind: str, key: str) -> tuple[Path, Path]:
        d = self.root / kind
        return d / f"{key}.json", d / f"{key}.npz"

    def __contains__(self, key: str) -> bool:
        kind = key.split("-", 1)[0]
        return self._paths(kind, key)[0].exists()

    def keys(self, kind: str) -> list[str]:
        """Keys of the records stored for ``kind`` (unchecked)."""
        d = self.root / kind
        if not d.is_dir():
            return []
        # hidden names are files being written (lowdisc.files), not finished records
        return sorted(p.stem for p in d.glob("*.json") if not p.name.startswith("."))

    def save(self, task: Task, result: dict, *, timing: dict | None = None,
             arrays: dict | None = None) -> None:
        """Store a finished task: arrays first, then the checksummed record."""
        rec_path, arr_path = self._paths(task.kind, task.key)
        rec_path.parent.mkdir(parents=True, exist_ok=True)
        manifest = None
        if arrays:
            buf = io.BytesIO()
            np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
            data = buf.getvalue()
            write_bytes(arr_path, data)
            manifest = {"file": arr_path.name, "sha256": _sha256(data), "names": sorted(arrays)}
        record = {
            "key": task.key,
            "kind": task.kind,
            "params": dict(task.params),
            "result": result,
            "timing": timing or {},
            "arrays": manifest,
        }
        record["checksum"] = _sha256(canonical_json(record).encode())
        write_bytes(rec_path, (json.dumps(record, sort_keys=True, indent=1) + "\n").encode())

    def _check(self, task_or_key, kind=None) -> dict:
        key = task_or_key.key if isinstance(task_or_key, Task) else task_or_key
        kind = task_or_key.kind if isinstance(task_or_key, Task) else key.split("-", 1)[0]
        rec_path, arr_path = self._paths(kind, key)
        try:
            record = json.loads(rec_path.read_text())
            checksum = record.pop("checksum")
        except (OSError, ValueError, KeyError, AttributeError, TypeError) as exc:
            raise CorruptRecordError(f"{rec_path}: unreadable record ({exc})") from exc
        if _sha256(canonical_json(record).encode()) != checksum:
            raise CorruptRecordError(f"{rec_path}: checksum mismatch")
        if record.get("key") != key:
            raise CorruptRecordError(f"{rec_path}: holds key {record.get('key')!r}")
        if isinstance(task_or_key, Task) and record["params"] != dict(task_or_key.params):
            raise CorruptRecordError(f"{rec_path}: params differ from the task's")
        if record["arrays"] is not None:
            try:
                data = arr_path.read_bytes()
            except OSError as exc:
                raise CorruptRecordError(f"{arr_path}: missing arrays ({exc})") from exc
            if _sha256(data) != record["arrays"]["sha256"]:
                raise CorruptRecordError(f"{arr_path}: arrays checksum mismatch")
        return record

    def load(self, task_or_key) -> dict:
        """The verified record (``key, kind, params, result, timing, arrays``).

        Raises FileNotFoundError if absent, :class:`CorruptRecordError` if it fails its
        checksum.
        """
        key = task_or_key.key if isinstance(task_or_key, Task) else task_or_key
        if key not in self:
            raise FileNotFoundError(f"no stored result for {key!r} under {self.root}")
        return self._check(task_or_key)

    def arrays(self, task_or_key) -> dict:
        """The verified arrays of a stored task (empty dict if it has none)."""
        record = self.load(task_or_key)
        if record["arrays"] is None:
            return {}
        _, arr_path = self._paths(record["kind"], record["key"])
        data = arr_path.read_bytes()
        if _sha256(data) != record["arrays"]["sha256"]:  # changed since load: still refuse
            raise CorruptRecordError(f"{arr_path}: arrays checksum mismatch")
        with np.load(io.BytesIO(data)) as z:
            return {k: z[k] for k in z.files}

    def quarantine(self, key: str, reason: str) -> Path:
        """Move a corrupt record (and its arrays) to ``corrupt/`` and warn."""
        kind = key.split("-", 1)[0]
        dest = self.root / "corrupt"
        dest.mkdir(exist_ok=True)
        for p in self._paths(kind, key):
            if p.exists():
                os.replace(p, dest / p.name)
        warnings.warn(f"corrupt stored result {key} ({reason}); moved to {dest}, recomputing",
                      CorruptRecordWarning, stacklevel=2)
        return dest

    def partition(self, tasks) -> tuple[list[Task], list[Task], list[str]]:
        """Split tasks into (done, todo) after verifying every stored record.

        Corrupt records are quarantined (with a :class:`CorruptRecordWarning`) and their
        tasks returned in ``todo``; the third value lists the corrupt keys.
        """
        done, todo, corrupt = [], [], []
        for task in tasks:
            if task.key not in self:
                todo.append(task)
                continue
            try:
                self._check(task)
            except CorruptRecordError as exc:
                self.quarantine(task.key, str(exc))
                corrupt.append(task.key)
                todo.append(task)
            else:
                done.append(task)
        return done, todo, corrupt
