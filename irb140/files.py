"""Writing files so that a reader never sees half of one: a temporary file in the same folder,
flushed to disk, then renamed over the target. A failed write leaves the old file as it was."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, newline: str | None = None):
    """Open ``path`` for writing text; it appears (whole) only when the block ends without error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", newline=newline) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_json(path: str | os.PathLike, data, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON to ``path``, atomically."""
    with atomic_open(path) as stream:
        json.dump(data, stream, indent=indent)
    return Path(path)
