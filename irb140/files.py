"""Writing files so that a reader never sees half of one: a temporary file in the same folder,
flushed to disk, then renamed over the target. A failed write leaves the old file as it was.

The file gets the mode any new file would get (0666 less the umask), or keeps the mode of the file
it replaces: a classroom server's other users and its web server can read what the demo writes,
exactly as they could before. Temporary files carry the writer's process id, so those left by a
writer that was killed (kill -9 during a save) are removed by the next write to the same file.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
from pathlib import Path


def current_umask() -> int:
    """This process's umask (read from /proc where it can be, so that nothing is changed)."""
    with contextlib.suppress(OSError, ValueError, StopIteration):
        status = Path("/proc/self/status").read_text().splitlines()
        return int(next(line for line in status if line.startswith("Umask:")).split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path):
    """Delete temporary files of ``path`` whose writer process no longer runs."""
    pattern = re.compile(rf"^\.{re.escape(path.name)}\.(\d+)\.[^.]+\.tmp$")
    with contextlib.suppress(OSError):
        for entry in path.parent.iterdir():
            match = pattern.match(entry.name)
            if match and int(match.group(1)) != os.getpid() and not _alive(int(match.group(1))):
                with contextlib.suppress(OSError):
                    entry.unlink()


def checked_target(path: str | os.PathLike) -> Path:
    """``path`` as a Path, with a clear error for what can never become a file there."""
    if str(path) == "":
        raise ValueError("path: an empty file name; give the file to write")
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a directory; give a file name inside it")
    return path


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, newline: str | None = None):
    """Open ``path`` for writing text; it appears (whole) only when the block ends without error."""
    path = checked_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    try:
        mode = path.stat().st_mode & 0o7777
    except OSError:
        mode = 0o666 & ~current_umask()
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
    try:
        os.fchmod(handle, mode)  # mkstemp makes 0600 files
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


def cache_dir() -> Path:
    """Where derived models are kept: ``$IRB140_CACHE_DIR``, else ``$XDG_CACHE_HOME/irb140``,
    else ``~/.cache/irb140``."""
    if os.environ.get("IRB140_CACHE_DIR"):
        return Path(os.environ["IRB140_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "irb140"
