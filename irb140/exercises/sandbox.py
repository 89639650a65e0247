"""Where graded answers run: a bubblewrap sandbox the student's code cannot see out of.

Grading never runs a student's code in the grader's process, nor in the student's notebook
kernel. :class:`Session` starts ``_runner.py`` (beside this file) inside `bubblewrap
<https://github.com/containers/bubblewrap>`_:

* as an unprivileged user (``nobody``: the grader drops to it with ``setpriv`` when it runs as
  root; otherwise the user namespace maps the grader's own user to it, with no capabilities);
* with no network (its own loopback only), its own process and IPC namespaces, a new session;
* seeing only the Python installation, the virtual environment and the package, all read-only,
  and a throwaway ``/tmp`` of bounded size as its home and working folder: no course folder, no
  gradebook, no other student's work, no teacher's file;
* with the package modules the exercise asks the student to write replaced by empty files (and
  the package's compiled ``__pycache__`` copies hidden), so that no trick inside Python can make
  them do the work;
* with the guard of ``guard.c`` (a C audit hook and a seccomp filter, see ``_runner.py``) installed
  before the student's first line;
* with CPU-time, memory, file-size and thread limits, and a wall-clock limit the grader enforces by
  killing the whole sandbox.

Everything that comes back is data, decoded by :func:`decode` (numbers, text, lists, arrays and
a few tagged kinds; never a pickle); the grader compares it with references it computed itself.
"""

from __future__ import annotations

import functools
import importlib.util
import io
import json
import os
import pickle
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..cache import terms_from_json
from ..native import python_extension
from ..ring import TrigRing
from ..tasks import canonical_result, Task
from .feedback import TimeUp, Wrong

RUNNER = Path(__file__).resolve().with_name("_runner.py")
GUARD_SOURCE = Path(__file__).resolve().with_name("guard.c")
GUARD = "/opt/irb140-guard/_irb140_guard.so"  # where the sandbox sees the built guard
PACKAGE = Path(__file__).resolve().parent.parent
NOBODY = 65534
# what answers may use beside the lesson's own imports: loaded before the guard, which lets no
# compiled module load after it
PRELOAD = ("numpy", "numpy.random", "numpy.linalg", "numpy.fft", "scipy.optimize", "scipy.integrate", "scipy.linalg",
           "scipy.interpolate", "scipy.spatial.transform", "irb140.robot")
FRAME_HEADER = 4


@dataclass(frozen=True)
class Limits:
    """The bounds of one sandbox.

    Parameters
    ----------
    wall_s : float
        Wall-clock time for the whole session (start, every run and call), s.
    call_s : float
        Wall-clock time for one run of the answer cells or one call of the student's function, s.
    cpu_s : int
        CPU time of the sandboxed process, s.
    memory_bytes : int
        Its address space.
    tmp_bytes : int
        The size of its ``/tmp``.
    processes : int
        Processes and threads it may have (when the grader runs as root).
    answer_bytes : int
        The largest frame it may send back.
    channel_bytes : int
        What it may send besides its answers in all (the source it compiled, the forbidden uses).

    Examples
    --------
    >>> Limits().call_s
    30.0
    """

    wall_s: float = 90.0
    call_s: float = 30.0
    cpu_s: int = 90
    memory_bytes: int = 3 << 30
    tmp_bytes: int = 256 << 20
    processes: int = 256
    answer_bytes: int = 64 << 20
    channel_bytes: int = 8 << 20


class SandboxUnavailable(RuntimeError):
    """The sandbox cannot be started here; the message says what to install or change.

    Examples
    --------
    >>> issubclass(SandboxUnavailable, RuntimeError)
    True
    """


class AnswerFailed(Wrong):
    """The student's side stopped answering: it died, ran past its time, or broke the channel.

    A :class:`irb140.exercises.feedback.Wrong`, so a checker shows its message as feedback.

    Examples
    --------
    >>> issubclass(AnswerFailed, Wrong)
    True
    """


class StudentException(Exception):
    """Base of the exceptions that stand for the student's own (named like theirs).

    Examples
    --------
    >>> str(student_exception("ZeroDivisionError", "division by zero"))
    'division by zero'
    """


_EXCEPTION_TYPES: dict[str, type] = {}


def student_exception(name: str, message: str) -> Exception:
    """An exception named like the one the student's code raised, carrying its message.

    Parameters
    ----------
    name : str
        The type's name as the sandbox reported it.
    message : str
        Its message.

    Returns
    -------
    Exception
        ``NotImplementedError`` for an unfilled stub, else a :class:`StudentException`.

    Examples
    --------
    >>> type(student_exception("KeyError", "'x'")).__name__
    'KeyError'
    """
    if name == "NotImplementedError":
        return NotImplementedError(message)
    clean = re.sub(r"\W", "_", name)[:60] or "Error"
    if not clean.isidentifier():
        clean = f"Error_{clean}"
    kind = _EXCEPTION_TYPES.setdefault(clean, type(clean, (StudentException,), {}))
    return kind(message)


class Opaque:
    """Something the student's code returned that is not plain data (named by its type only).

    Attributes
    ----------
    type_name : str
        The name of the student's type.

    Examples
    --------
    >>> repr(opaque("mymodule.Thing"))
    '<a Thing object>'
    """

    type_name = "object"

    def __repr__(self):
        return f"<a {self.type_name} object>"


def opaque(type_name: str) -> Opaque:
    """An :class:`Opaque` whose class is named like the student's type (so messages can say it).

    Parameters
    ----------
    type_name : str
        The type, ``module.Qualname``.

    Returns
    -------
    Opaque

    Examples
    --------
    >>> type(opaque("numpy.ma.core.MaskedArray")).__name__
    'MaskedArray'
    """
    short = re.sub(r"\W", "_", str(type_name).split(".")[-1])[:60] or "object"
    if not short.isidentifier():
        short = f"type_{short}"
    return _opaque_type(short)()


@functools.lru_cache(maxsize=256)
def _opaque_type(short: str) -> type:
    return type(short, (Opaque,), {"type_name": short})


# --- decoding what comes back ---------------------------------------------------------------------------

_DTYPE = re.compile(r"^[<>=|]?[biufc]\d{1,2}$")


MAX_ITEMS = 1_000_000  # numbers (and other items) in one decoded answer (the largest an exercise asks: 10^4)


def decode(node, depth: int = 0, budget: list | None = None):
    """The sandbox's JSON data as Python values (see ``_runner.encode``); anything malformed, or larger
    than :data:`MAX_ITEMS` items in all (a range counts its length), is an :class:`AnswerFailed`.

    Parameters
    ----------
    node : object
        What ``json.loads`` gave.
    depth : int
        The nesting so far.
    budget : list of int, optional
        The items still allowed (shared by the calls on one answer).

    Returns
    -------
    object

    Raises
    ------
    AnswerFailed
        For data the sandbox never writes.

    Examples
    --------
    >>> decode({"$nd": "<f8", "shape": [2], "data": [1.0, 2.5]})
    array([1. , 2.5])
    >>> decode({"$tuple": [1, {"$complex": [0.0, 1.0]}]})
    (1, 1j)
    """
    budget = [MAX_ITEMS] if budget is None else budget
    _spend(budget, 1)
    if depth > 60:
        raise AnswerFailed("your answer is nested too deeply to check")
    if node is None or isinstance(node, (bool, int, float, str)):
        return node
    if isinstance(node, list):
        return [decode(item, depth + 1, budget) for item in node]
    if not isinstance(node, dict) or len(node) > 4:
        raise AnswerFailed("the check could not read your answer back")
    try:
        return _decode_tagged(node, depth, budget)
    except (KeyError, TypeError, ValueError, OverflowError) as error:
        raise AnswerFailed(f"the check could not read your answer back ({str(error)[:200]})") from None


def _spend(budget: list, items: int) -> None:
    budget[0] -= items
    if budget[0] < 0:
        raise AnswerFailed(f"your answer holds more than the {MAX_ITEMS:,} items the check reads")


def _decode_tagged(node: dict, depth: int, budget: list):
    if "$nd" in node:
        return _decode_array(node, depth, budget)
    if "$tuple" in node:
        return tuple(decode(item, depth + 1, budget) for item in node["$tuple"])
    if "$dict" in node:
        pairs = [decode(pair, depth + 1, budget) for pair in node["$dict"]]
        out = {}
        for key, value in pairs:
            out[key if not isinstance(key, (list, dict)) else repr(key)] = value
        return out
    if "$range" in node:
        start, stop, step = (int(x) for x in node["$range"])
        numbers = range(start, stop, step)
        _spend(budget, len(numbers))
        return numbers
    if "$complex" in node:
        real, imag = node["$complex"]
        return complex(float(real), float(imag))
    if "$int" in node:
        text = str(node["$int"])
        if not re.fullmatch(r"-?\d{1,100}", text):
            raise ValueError("not an integer")
        return int(text)
    if "$scalar" in node:
        dtype = _dtype(node["$scalar"])
        return dtype.type(decode(node["value"], depth + 1, budget))
    if "$other" in node:
        return opaque(node["$other"])
    if "$task_result" in node:
        return _decode_task_result(node["$task_result"], budget)
    raise ValueError(f"unknown kind {sorted(node)}")


def _dtype(text) -> np.dtype:
    if not isinstance(text, str) or not _DTYPE.match(text):
        raise ValueError(f"not a number type: {text!r}")
    dtype = np.dtype(text)
    if dtype.itemsize > 16:
        raise ValueError(f"not a number type: {text!r}")
    return dtype.newbyteorder("=")


def _decode_array(node: dict, depth: int, budget: list) -> np.ndarray:
    shape = tuple(int(x) for x in node["shape"])
    if len(shape) > 32 or any(x < 0 for x in shape):
        raise ValueError("not an array shape")
    data = node["data"]
    if not isinstance(data, list) or len(data) != (int(np.prod(shape, dtype=object)) if shape else 1):
        raise ValueError("the array's data do not fit its shape")
    _spend(budget, len(data))
    if node["$nd"] == "O":
        out = np.empty(len(data), dtype=object)
        for index, item in enumerate(data):
            out[index] = decode(item, depth + 1, budget)
        return out.reshape(shape)
    dtype = _dtype(node["$nd"])
    if dtype.kind == "c":
        values = [complex(float(re_), float(im)) for re_, im in data]
    else:
        if not all(isinstance(x, (bool, int, float)) for x in data):
            raise ValueError("an array of numbers holds something else")
        values = data
    return np.array(values, dtype=dtype).reshape(shape)


def _decode_task_result(data: dict, budget: list):
    quantity, rows, column, pair = data["task"]
    if quantity not in ("M", "G", "Cqd"):
        raise ValueError(f"not a task: {quantity!r}")
    dof = int(data["dof"])
    if not 0 < dof <= 12:
        raise ValueError("not a task result")
    task = Task(quantity, tuple(int(r) for r in rows), None if column is None else int(column),
                None if pair is None else tuple(int(x) for x in pair))
    prismatic = tuple(bool(x) for x in data["prismatic"])
    generators = TrigRing(dof, (), prismatic).generators
    terms = {}
    for key, value in data["terms"]:
        if not (isinstance(key, list) and key and key[0] in ("M", "G", "Cqd")
                and all(isinstance(x, int) and not isinstance(x, bool) for x in key[1:])):
            raise ValueError("not a task result's key")
        _spend(budget, 100 * len(value) if isinstance(value, list) else 1)  # a term costs far more than a number
        terms[tuple(key)] = terms_from_json(value, generators)
    return canonical_result(task, terms, float(data["seconds"]), dof, (), prismatic)


# --- the sandbox -------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=1)
def guard_file() -> str | None:
    """The sandbox's C guard (``guard.c``), built once per Python into the private cache and
    identity-checked; None where it cannot be built.

    Returns
    -------
    str or None
        The built module's path.

    Examples
    --------
    >>> guard_file() is None or guard_file().endswith(".so")
    True
    """
    module = python_extension(GUARD_SOURCE.read_text(), "_irb140_guard", "irb140-grading-guard")
    return None if module is None else module.__file__


def sandbox_problem() -> str | None:
    """Why graded answers cannot run in a sandbox here (None when they can).

    Returns
    -------
    str or None

    Examples
    --------
    >>> sandbox_problem() is None or "bubblewrap" in sandbox_problem()
    True
    """
    if not sys.platform.startswith("linux"):
        return (f"grading runs students' code in a bubblewrap sandbox, which needs Linux (this is {sys.platform}); "
                "grade on a Linux machine, or in WSL 2 on Windows")
    if shutil.which("bwrap") is None:
        return ("grading runs students' code in a bubblewrap sandbox, and `bwrap` is not installed: "
                "apt install bubblewrap (Debian, Ubuntu), dnf install bubblewrap (Fedora)")
    if os.geteuid() == 0 and shutil.which("setpriv") is None:
        return "grading as root drops to the user nobody with `setpriv` (util-linux), which is not installed"
    if guard_file() is None:
        return ("grading's guard is a small C extension, and it cannot be built here: it needs a C compiler and "
                "Python's C headers (Debian, Ubuntu: apt install gcc python3-dev)")
    return None


def _system_binds() -> list[str]:
    """The system folders every program needs, read-only (links kept as links: merged /usr)."""
    args = []
    for folder in ("/usr", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32", "/etc"):
        if os.path.islink(folder):
            args += ["--symlink", os.readlink(folder), folder]
        elif os.path.isdir(folder):
            args += ["--ro-bind", folder, folder]
    return args


def _python_binds(package: Path) -> list[str]:
    """The interpreter, its standard library, the environment and the package, read-only."""
    roots = {Path(sys.prefix), Path(sys.base_prefix), Path(sys.exec_prefix), Path(sys.executable).resolve().parent.parent,
             package}
    roots = {root for root in roots if not str(root).startswith(("/usr/", "/etc/")) and root != Path("/usr")}
    kept = sorted(root for root in roots if not any(other != root and other in root.parents for other in roots))
    # the folders above them, searchable (bwrap would make them 0700: nobody could reach the binds)
    above = sorted({parent for root in kept for parent in root.parents if parent != Path("/")}, key=lambda p: len(p.parts))
    return ([arg for folder in above for arg in ("--perms", "0755", "--dir", str(folder))]
            + [arg for root in kept for arg in ("--ro-bind", str(root), str(root))])


ESCAPE_MODULES = ("_cffi_backend", "_testcapi", "_testinternalcapi", "_testbuffer", "_testclinic", "_testmultiphase",
                  "_testimportmultiple", "_testsinglephase", "_xxtestfuzz", "_ctypes_test", "xxlimited", "xxlimited_35",
                  "_xxsubinterpreters", "_xxinterpchannels", "_interpreters", "_interpchannels", "_interpqueues")
"""Extension modules the sandbox has as empty files: C calls and unmarshalling no audit event sees."""


def _escape_files() -> list[str]:
    """Where the modules of :data:`ESCAPE_MODULES` lie in this Python (those it has)."""
    found = []
    for name in ESCAPE_MODULES:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        if spec is not None and spec.origin and Path(spec.origin).is_file():
            found.append(str(Path(spec.origin).resolve()))
    return found


def _hidden_files(package: Path, forbidden_files: frozenset) -> list[str]:
    """Empty files in place of the forbidden modules and of :data:`ESCAPE_MODULES`, and no compiled
    copies of the package."""
    args = []
    for path in [*sorted(forbidden_files), *_escape_files()]:
        if Path(path).is_file() and Path(path) != RUNNER:
            args += ["--ro-bind", "/dev/null", path]
    for cache in sorted(package.rglob("__pycache__")):
        args += ["--tmpfs", str(cache)]
    return args


def sandbox_command(forbidden_files: frozenset, limits: Limits = Limits()) -> list[str]:
    """The ``bwrap`` command line that starts the runner in a sandbox (see the module docstring).

    Parameters
    ----------
    forbidden_files : frozenset of str
        The package's source files the sandbox has as empty files.
    limits : Limits
        The bounds (the size of ``/tmp``).

    Returns
    -------
    list of str

    Examples
    --------
    >>> command = sandbox_command(frozenset())
    >>> command[0].endswith("bwrap") and "--unshare-net" in command
    True
    """
    bwrap = shutil.which("bwrap") or "bwrap"
    # the throwaway /tmp first, so that a package or environment that lies under /tmp is bound over it
    args = [bwrap, *_system_binds(), "--proc", "/proc", "--dev", "/dev",
            "--perms", "1777", "--size", str(limits.tmp_bytes), "--tmpfs", "/tmp", "--perms", "0777", "--dir", "/tmp/home",
            *_python_binds(PACKAGE), *_hidden_files(PACKAGE, forbidden_files),
            "--dir", "/opt", "--dir", str(Path(GUARD).parent), "--ro-bind", guard_file() or "/dev/null", GUARD,
            "--chdir", "/tmp/home",
            "--unshare-ipc", "--unshare-pid", "--unshare-net", "--unshare-uts", "--unshare-cgroup-try",
            "--die-with-parent", "--new-session"]
    interpreter = [sys.executable, "-I", "-B", str(RUNNER)]
    if os.geteuid() == 0:  # a real unprivileged user: bwrap mounts as root, setpriv drops to nobody
        return [*args, "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID", "--",
                shutil.which("setpriv") or "setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups",
                "--inh-caps=-all", "--bounding-set=-all", "--no-new-privs", *interpreter]
    return [*args, "--unshare-user", "--uid", str(NOBODY), "--gid", str(NOBODY), "--cap-drop", "ALL", "--",
            *interpreter]


def _environment() -> dict[str, str]:
    return {"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": "/tmp/home", "TMPDIR": "/tmp",
            "LANG": "C.UTF-8", "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1", "IPP_NONINTERACTIVE": "1", "PYTHONHASHSEED": "0", "TQDM_DISABLE": "1"}


def _module_name(path: str) -> str | None:
    """``.../irb140/rnea.py`` -> ``irb140.rnea`` (None for what is not a package module)."""
    try:
        relative = Path(path).resolve().relative_to(PACKAGE.parent)
    except ValueError:
        return None
    parts = list(relative.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _clean(value):
    """JSON data with every string as UTF-8 can write it (a lone surrogate, which JSON can carry, replaced)."""
    if isinstance(value, str):
        return value if value.isascii() else value.encode("utf-8", "replace").decode("utf-8")
    if isinstance(value, list):
        return [_clean(item) for item in value]
    if isinstance(value, dict):
        return {_clean(key): _clean(item) for key, item in value.items()}
    return value


def _is_error(value) -> bool:
    """Whether a reply's error is what the runner sends: a type's name and a message."""
    return isinstance(value, dict) and isinstance(value.get("type"), str) and isinstance(value.get("message"), str)


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (its children, theirs, ...), from /proc."""
    parents = {}
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            parents[int(entry.name)] = int(entry.joinpath("stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, frontier = [], [pid]
    while frontier:
        children = [child for child, parent in parents.items() if parent in frontier]
        found += children
        frontier = children
    return found


def _running(pid: int) -> bool:
    """Whether ``pid`` is alive and not a zombie."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


@dataclass
class RunReport:
    """What running the answer cells gave.

    Parameters
    ----------
    defined : list of str
        The names asked for that the cells defined.
    callable : list of str
        Those of them that are functions.
    error : dict or None
        The answer cell's own error (type, message), if it raised.
    notes : list of dict
        Errors of the earlier answer cells it ran first.

    Examples
    --------
    >>> RunReport(["beta"], [], None, []).defined
    ['beta']
    """

    defined: list
    callable: list
    error: dict | None
    notes: list


@dataclass
class Session:
    """One sandbox for one exercise: start it, run the answer cells, call or read what they define.

    Parameters
    ----------
    forbidden : frozenset
        What the student's code may not use: package files (left out of the sandbox), ``file:function``
        entries (replaced by stand-ins), and the generated-code marker (as for
        :func:`irb140.exercises.feedback.call_student`).
    prelude : list of str
        The lesson's import statements, run before the student's code.
    placeholders : list of str
        Names bound to stand-ins that do nothing useful (the lesson's check functions).
    recipes : dict
        Name -> recipe of what the sandbox prepares itself (``("model", robot, "G")``,
        ``("cluster", engines)``), with the grader's own counterpart in ``local``.
    local : dict
        Name -> the grader's object that stands for that prepared name in call arguments.
    limits : Limits
        The bounds.
    preload : tuple of str
        Modules imported before the guard goes up (after it, no compiled module can be loaded).

    Examples
    --------
    The sandbox needs bubblewrap; its use::

        with Session(frozenset(), ["import numpy as np"], [], {}, {}) as session:
            session.run({}, ["def double(x):\\n    return 2 * x"], ["double"])
            session.function("double")(np.arange(3))        # array([0, 2, 4])
    """

    forbidden: frozenset
    prelude: list
    placeholders: list
    recipes: dict
    local: dict
    limits: Limits = field(default_factory=Limits)
    preload: tuple = PRELOAD
    seen: list = field(default_factory=list)
    compiled: list = field(default_factory=list)

    def __post_init__(self):
        self.process = None
        self._stderr = None
        self._limit_s = self.limits.call_s
        self._side_bytes = 0
        self._watchdog = None

    # lifecycle
    def __enter__(self) -> "Session":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        problem = sandbox_problem()
        if problem:
            raise SandboxUnavailable(problem)
        files = frozenset(entry for entry in self.forbidden if entry.endswith(".py") and ":" not in entry)
        functions = [entry.rsplit(":", 1) for entry in self.forbidden if ":" in entry]
        self._stderr = tempfile.TemporaryFile()
        self.process = subprocess.Popen(sandbox_command(files, self.limits), stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=self._stderr, env=_environment(),
                                        start_new_session=True, close_fds=True)
        self.deadline = time.monotonic() + self.limits.wall_s
        # a write to a sandbox that stopped reading would block for ever: past the deadline (and a little
        # grace for the reply), the watchdog kills the sandbox, and the write fails
        self._watchdog = threading.Timer(self.limits.wall_s + 5.0, self._kill)
        self._watchdog.daemon = True
        self._watchdog.start()
        setup = {
            "limits": {"RLIMIT_CPU": int(self.limits.cpu_s), "RLIMIT_AS": int(self.limits.memory_bytes),
                       "RLIMIT_FSIZE": int(self.limits.tmp_bytes), "RLIMIT_CORE": 0,
                       # processes and threads of the user nobody (when the grader drops to it; as another
                       # user the count would take in that user's own processes)
                       **({"RLIMIT_NPROC": int(self.limits.processes)} if os.geteuid() == 0 else {})},
            "prelude": list(self.prelude), "placeholders": list(self.placeholders), "preload": list(self.preload),
            "recipes": dict(self.recipes),
            "forbidden_modules": sorted({name for name in map(_module_name, files) if name}),
            "forbidden_files": sorted(files),
            "forbidden_functions": [(_module_name(path), name) for path, name in functions if _module_name(path)],
            "fenced_files": [(path, name) for path, name in functions],
            "allowed_roots": sorted({sys.prefix, sys.base_prefix, sys.exec_prefix, str(PACKAGE)}),
            "guard": GUARD,
        }
        self._send(pickle.dumps(setup))
        reply = self._receive(self.limits.wall_s)
        if not reply.get("ready"):
            raise SandboxUnavailable(f"the grading sandbox did not start: {self._fatal(reply)}")

    def _kill(self) -> None:
        """Kill the sandbox and everything in it, from any thread (the watchdog's too)."""
        process = self.process
        if process is None or process.poll() is not None:
            return
        for pid in [process.pid, *_descendants(process.pid)]:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def close(self) -> None:
        """Stop the sandbox and everything in it (the student's threads and processes, a cluster)."""
        if self._watchdog is not None:
            self._watchdog.cancel()
        if self.process is not None and self.process.poll() is None:
            inside = _descendants(self.process.pid)
            for pid in [self.process.pid, *inside]:
                try:
                    os.kill(pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
            deadline = time.monotonic() + 10
            while inside and time.monotonic() < deadline:
                inside = [pid for pid in inside if _running(pid)]
                time.sleep(0.02)
        if self.process is not None:
            self.process.wait()
            for stream in (self.process.stdin, self.process.stdout):
                stream.close()
        if self._stderr is not None:
            self._stderr.close()
        self.process = None

    # requests
    def run(self, inputs: dict, cells: list[str], defines: list[str], inert: tuple = (), push: tuple = ()) -> RunReport:
        """A fresh namespace with the lesson's imports and ``inputs`` (those named in ``push`` also
        pushed to the engines of the prepared ``client``), then ``cells`` in order (the answer cell
        last); returns what it defined. Forbidden uses go to :attr:`seen`."""
        reply = self._request({"op": "run", "inputs": self._pickle(inputs), "cells": list(cells),
                               "defines": list(defines), "inert": list(inert), "push": list(push)})
        names = [reply.get("defined"), reply.get("callable")]
        error, notes = reply.get("error"), reply.get("notes")
        if not (all(isinstance(n, list) and all(isinstance(x, str) for x in n) for n in names)
                and (error is None or _is_error(error)) and isinstance(notes, list)):
            raise AnswerFailed("the check could not read back what your answer cell defined")
        asked = set(defines)
        return RunReport([n for n in names[0] if n in asked], [n for n in names[1] if n in asked], error,
                         [note for note in notes if _is_error(note)])

    def values(self, names: list[str]) -> dict:
        """The values the answer cells defined, decoded (a name they did not define is missing)."""
        reply = self._request({"op": "get", "names": list(names)})
        values = reply.get("values")
        if not isinstance(values, dict) or not all(name in values for name in names):
            raise AnswerFailed("the check could not read your answer back")
        budget = [MAX_ITEMS]
        return {name: decode(values[name], budget=budget) for name in names
                if not (isinstance(values[name], dict) and values[name].get("$missing") is True)}

    def call(self, name: str, args: list) -> tuple:
        """``name(*args)`` in the sandbox: (its decoded value, the forbidden code it tried)."""
        before = len(self.seen)
        reply = self._request({"op": "call", "name": name, "args": self._pickle(list(args))})
        seen = self.seen[before:]
        if "error" in reply:
            if seen:
                return None, seen
            error = reply["error"]
            if not _is_error(error):
                raise AnswerFailed("the check could not read your function's error back")
            raise student_exception(error["type"], error["message"])
        if "value" not in reply:
            raise AnswerFailed("the check could not read your function's value back")
        return decode(reply["value"]), seen

    def function(self, name: str) -> "RemoteFunction":
        """The student's function ``name`` as a callable the checkers use like a local one."""
        return RemoteFunction(self, name)

    # the channel
    def _pickle(self, value) -> bytes:
        local = self.local

        class Pickler(pickle.Pickler):
            def persistent_id(self, obj):
                for name, mine in local.items():
                    if mine is None:
                        continue
                    if obj is mine or (callable(obj) and callable(mine) and type(obj) is type(mine) and obj == mine):
                        return name
                return None
        buffer = io.BytesIO()
        Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
        return buffer.getvalue()

    def _request(self, message: dict) -> dict:
        self._send(pickle.dumps(message))
        reply = self._receive(self.limits.call_s)
        if "fatal" in reply:
            raise AnswerFailed(f"the graded run stopped: {self._fatal(reply)}")
        return reply

    def _send(self, data: bytes) -> None:
        if self.process is None:
            raise AnswerFailed("the sandbox of this exercise was stopped earlier (a time limit ran out)")
        try:
            self.process.stdin.write(len(data).to_bytes(FRAME_HEADER, "big") + data)
            self.process.stdin.flush()
        except (BrokenPipeError, OSError):
            raise AnswerFailed(self._ended()) from None

    def _receive(self, timeout: float) -> dict:
        """The next reply frame; frames the guard sends on its own (``seen``, ``compiled``) are kept."""
        deadline = min(time.monotonic() + timeout, self.deadline)
        self._limit_s = max(0.0, deadline - time.monotonic())
        while True:
            header = self._read(FRAME_HEADER, deadline)
            size = int.from_bytes(header, "big")
            if size > self.limits.answer_bytes:
                self.close()
                raise AnswerFailed(f"your answer is larger than the check accepts ({size / 1e6:.0f} MB)")
            try:
                message = _clean(json.loads(self._read(size, deadline)))
            except (ValueError, RecursionError):
                self.close()
                raise AnswerFailed("the check could not read your answer back (the channel was written to)") from None
            if not isinstance(message, dict):
                raise AnswerFailed("the check could not read your answer back")
            side = message.get("seen", message.get("compiled")) if len(message) == 1 else None
            if isinstance(side, str):
                self._side_bytes += len(side)
                if self._side_bytes > self.limits.channel_bytes:
                    self.close()
                    raise AnswerFailed("your code sent the check more than it accepts (source compiled, forbidden uses)")
                (self.seen if "seen" in message else self.compiled).append(side if "compiled" in message else side[:200])
            else:
                return message

    def _read(self, size: int, deadline: float) -> bytes:
        chunks, fd = [], self.process.stdout.fileno()
        while size:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                self.close()
                raise TimeUp(self._limit_s)
            chunk = os.read(fd, min(size, 1 << 20))
            if not chunk:
                message = self._ended()
                self.close()
                raise AnswerFailed(message)
            chunks.append(chunk)
            size -= len(chunk)
        return b"".join(chunks)

    def _ended(self) -> str:
        code = self.process.wait(timeout=5) if self.process is not None else None
        if code is not None and code < 0 and -code in (signal.SIGXCPU, signal.SIGKILL):
            return "your code ran out of time (CPU limit) and was stopped"
        return ("your code ended the graded run (it exited, crashed, or used more memory than the "
                f"{self.limits.memory_bytes >> 30} GB allowed)")

    def _fatal(self, reply: dict) -> str:
        fatal = reply.get("fatal") or {}
        detail = f"{fatal.get('type')}: {fatal.get('message')}" if fatal else str(reply)[:300]
        if self._stderr is not None:
            self._stderr.seek(0)
            tail = self._stderr.read()[-2000:].decode(errors="replace").strip()
            if tail:
                detail += f" ({tail})"
        return detail


@dataclass(frozen=True)
class RemoteFunction:
    """The student's function, running in a :class:`Session`; what the checkers call.

    :func:`irb140.exercises.feedback.call_student` calls :meth:`watched_call`, so that the
    forbidden code the sandbox refused is reported like a local watched call's.

    Parameters
    ----------
    session : Session
        The sandbox it runs in.
    name : str
        Its name in the answer cell.

    Examples
    --------
    Made by :meth:`Session.function`; ``function(*args)`` calls it in the sandbox.
    """

    session: Session
    name: str

    def __call__(self, *args):
        value, seen = self.watched_call(list(args), frozenset())
        if seen:
            raise AnswerFailed(f"your function used the package's own {seen[0]}")
        return value

    def watched_call(self, args: list, forbidden: frozenset) -> tuple:
        """(value, forbidden code seen) of one call; the sandbox must leave out at least ``forbidden``."""
        if not forbidden <= self.session.forbidden:
            raise AssertionError(f"the sandbox leaves out {sorted(self.session.forbidden)}, the check asks for "
                                 f"{sorted(forbidden)}")
        return self.session.call(self.name, args)


__all__ = ["AnswerFailed", "Limits", "Opaque", "RemoteFunction", "RunReport", "SandboxUnavailable", "Session",
           "StudentException", "decode", "opaque", "sandbox_command", "sandbox_problem", "student_exception"]
