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
import stat
import tempfile
from pathlib import Path


def current_umask() -> int:
    """This process's umask, read from /proc where it can be, so that nothing is changed.

    Returns
    -------
    int

    Examples
    --------
    >>> 0 <= current_umask() <= 0o777
    True
    """
    with contextlib.suppress(OSError, ValueError, StopIteration):
        status = Path("/proc/self/status").read_text().splitlines()
        return int(next(line for line in status if line.startswith("Umask:")).split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def process_alive(pid: int) -> bool:
    """Whether a process exists (ours or another user's).

    Parameters
    ----------
    pid : int
        The process id.

    Returns
    -------
    bool

    Examples
    --------
    >>> process_alive(os.getpid())
    True
    """
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path):
    """Delete the temporary files of ``path`` whose writer process no longer runs.

    A writer killed mid-write leaves ``path``'s temporary file behind (the file itself is
    untouched); this removes such leftovers and no file another live process is writing.

    Parameters
    ----------
    path : pathlib.Path
        The file whose temporaries are looked for.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> remove_stale_temporaries(Path(tempfile.mkdtemp()) / "model.json")
    """
    pattern = re.compile(rf"^\.{re.escape(path.name)}\.(\d+)\.[^.]+\.tmp$")
    with contextlib.suppress(OSError):
        for entry in path.parent.iterdir():
            match = pattern.match(entry.name)
            if match and int(match.group(1)) != os.getpid() and not process_alive(int(match.group(1))):
                with contextlib.suppress(OSError):
                    entry.unlink()


def checked_target(path: str | os.PathLike) -> Path:
    """A path to write to, with a clear error for what can never become a file there.

    Parameters
    ----------
    path : path
        Where a file is to be written.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        For an empty path, a folder, or a path whose parent is not a folder.

    Examples
    --------
    >>> checked_target("results/table.csv").name
    'table.csv'
    """
    if str(path) == "":
        raise ValueError("path: an empty file name; give the file to write")
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a directory; give a file name inside it")
    return path


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, newline: str | None = None, mode: int | None = None):
    """Open a file for writing text that appears, whole, only when the block ends without error.

    The text goes to a temporary file beside ``path``, renamed over it at the end; an error in
    the block leaves the old file as it was and removes the temporary one.

    Parameters
    ----------
    path : path
        The file to write.
    newline : str, optional
        As for :func:`open` (``""`` for the csv module).
    mode : int, optional
        The file's permission bits; default the mode of the file it replaces, else 0666 less the umask.

    Returns
    -------
    context manager
        Yields the open text file.

    Examples
    --------
    >>> import tempfile
    >>> target = Path(tempfile.mkdtemp()) / "notes.txt"
    >>> with atomic_open(target) as handle:
    ...     _ = handle.write("kept")
    >>> target.read_text()
    'kept'
    """
    path = checked_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    if mode is None:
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


def write_json(path: str | os.PathLike, data, indent: int | None = 2, mode: int | None = None) -> Path:
    """Write data as JSON, atomically (see :func:`atomic_open`).

    Parameters
    ----------
    path : path
        The file.
    data : JSON-ready value
        What to write.
    indent : int or None
        As for :func:`json.dump`.
    mode : int, optional
        As for :func:`atomic_open`.

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> written = write_json(Path(tempfile.mkdtemp()) / "a.json", {"joints": 6})
    >>> json.loads(written.read_text())
    {'joints': 6}
    """
    with atomic_open(path, mode=mode) as stream:
        json.dump(data, stream, indent=indent)
    return Path(path)


def cache_dir() -> Path:
    """Where derived models are kept.

    ``$IRB140_CACHE_DIR``, else ``$XDG_CACHE_HOME/irb140``, else ``~/.cache/irb140``. A relative
    ``XDG_CACHE_HOME`` is ignored, as the XDG Base Directory specification says (it would name a
    different folder from every working directory).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> cache_dir().name in ("irb140", os.environ.get("IRB140_CACHE_DIR", "irb140").rstrip("/").split("/")[-1])
    True
    """
    if os.environ.get("IRB140_CACHE_DIR"):
        return Path(os.environ["IRB140_CACHE_DIR"])
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "irb140"


# --- caches that this process trusts: whoever can write there can change what it computes or runs

def private_folder_problem(directory: Path) -> str | None:
    """Why a folder must not hold files this process trusts, or None when it may.

    It has to be ours and writable by nobody else; it is created (0700) when missing.

    Parameters
    ----------
    directory : pathlib.Path
        The folder.

    Returns
    -------
    str or None
        The reason, in a sentence; None when the folder may be used.

    Examples
    --------
    >>> import tempfile
    >>> private_folder_problem(Path(tempfile.mkdtemp()) / "cache") is None
    True
    """
    try:
        directory.mkdir(parents=True, exist_ok=True, mode=0o700)
        status = directory.stat()
    except OSError as error:
        return f"{directory} cannot be used ({error.strerror or error})"
    if status.st_uid != os.geteuid():
        return f"{directory} belongs to another user (uid {status.st_uid})"
    if status.st_mode & 0o022:
        return f"{directory} is writable by group or others (mode {stat.S_IMODE(status.st_mode):o})"
    if not os.access(directory, os.W_OK | os.X_OK):
        return f"{directory} is not writable"
    return None


def private_file_problem(path: Path) -> str | None:
    """Why a file must not be trusted (cached models, libraries this process loads), or None.

    A trusted file is a regular file (not a link), ours, and writable by nobody else.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    str or None
        The reason, in a sentence; None when the file may be trusted.

    Examples
    --------
    >>> import tempfile
    >>> private_file_problem(Path(tempfile.mkdtemp()) / "missing.json") is not None
    True
    """
    try:
        status = path.lstat()
    except OSError as error:
        return f"{path} cannot be read ({error.strerror or error})"
    if not stat.S_ISREG(status.st_mode):
        return f"{path} is not a regular file"
    if status.st_uid != os.geteuid():
        return f"{path} belongs to another user (uid {status.st_uid})"
    if status.st_mode & 0o022:
        return f"{path} is writable by group or others (mode {stat.S_IMODE(status.st_mode):o})"
    return None


def private_mode() -> int:
    """The mode of a file only its owner may change: 0644 less the umask.

    Returns
    -------
    int

    Examples
    --------
    >>> private_mode() & 0o022
    0
    """
    return 0o644 & ~current_umask()

__all__ = [
    "atomic_open", "cache_dir", "checked_target", "current_umask", "private_file_problem", "private_folder_problem",
    "private_mode", "process_alive", "remove_stale_temporaries", "write_json",
]
