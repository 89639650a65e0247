"""Native code: find a C compiler, build a shared library once, check its identity, load it.

The plumbing under :mod:`irb140.codegen`'s compiled backend. A library is cached under a name
derived from a hash of its source, the compiler flags, the compiler and the processor, and carries
that hash as its identity: a file without it is never opened (opening runs a library's
constructors), and a library that does not say it after opening is not used. The cache folder and
the file must be ours and writable by nobody else. Builds work in a folder of their own beside
the cache, which the next build removes if its process died, so a killed build leaves nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .files import cache_dir, private_file_problem, private_folder_problem, process_alive

# -ffast-math lets the compiler reorder sums (results move at the 1e-16 level) and call glibc's
# vector sin/cos; inputs are checked with finite_bits, since it also assumes no NaN or infinity.
# -march=native: the library is built for this processor (its flags are part of the cache key).
# -O2: measured on a quiet 2-core machine against -O1 and -O3 (issue 32), -O1 compiles an 8-joint Panda in
# 8.7 s instead of 12.3 s but runs 10-45 % slower (its batches of tau 39 against 71 M samples/s, one call of
# C qd 10.1 against 8.6 us); -O3 compiles large models longer for nothing measurable, and small ones a
# little longer for one calls about 8 % faster (the IRB 140's M 0.77 against 0.84 us): the model's
# library asks for it below irb140.codegen.O3_TERMS.
C_FLAGS = ("-O2", "-march=native", "-ffast-math", "-fPIC", "-shared", "-Werror=implicit-function-declaration")


def _processor() -> str:
    """What -march=native builds for: the CPU's feature flags (a cache shared between machines
    must not hand one a library built for another)."""
    import platform

    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                return platform.machine() + line
    return platform.machine() + platform.processor()


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else ``cc``, ``gcc`` or ``clang`` from PATH.

    Returns
    -------
    str or None
        Its path; None when there is none.

    Examples
    --------
    >>> find_compiler() is None or Path(find_compiler()).is_file()
    True
    """
    for candidate in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


class CompilerMissing(RuntimeError):
    """The compiled backend is not available: no working C compiler, or its library could not be
    built or put in place (callers fall back to NumPy with a warning).

    Examples
    --------
    >>> issubclass(CompilerMissing, RuntimeError)
    True
    """


def library_identity(source: str, compiler: str) -> str:
    """What a compiled library must say it is: a hash of its source, flags, compiler and processor.

    Parameters
    ----------
    source : str
        The C source (or the key standing for it).
    compiler : str
        The compiler's path.

    Returns
    -------
    str

    Examples
    --------
    >>> library_identity("int f;", "/usr/bin/cc").startswith("irb140-compiled-dynamics:")
    True
    """
    key = hashlib.sha256((source + " ".join(C_FLAGS) + compiler + _processor()).encode()).hexdigest()[:24]
    return f"irb140-compiled-dynamics:{key}"


def _identity_source(identity: str) -> str:
    return (f'const char irb140_identity_text[] = "{identity}";\n'
            "const char *irb140_identity(void) { return irb140_identity_text; }\n")


NO_MEMORY = -9999  # what a generated function returns when it could not allocate its work space (-1 and 1: the
# model's own refusals, such as a mass matrix that is not positive definite, which the checked route explains)


def _whole_elf(data: bytes) -> bool:
    """Whether an ELF file holds every segment and section header it declares: a library cut short
    (a full disk, a copy interrupted) can still carry its identity in the part that is left, and
    opening it crashes the process (SIGBUS on the missing pages). A file of another format passes.

    >>> _whole_elf(Path(sys.executable).read_bytes()), _whole_elf(Path(sys.executable).read_bytes()[:4096])
    (True, False)
    """
    if data[:4] != b"\x7fELF" or len(data) < 64 or data[4] not in (1, 2):
        return not data.startswith(b"\x7fELF")
    wide, order = data[4] == 2, "little" if data[5] == 1 else "big"

    def number(offset: int, size: int) -> int:
        return int.from_bytes(data[offset:offset + size], order)

    table, entry, count = (number(0x20, 8), number(0x36, 2), number(0x38, 2)) if wide else \
        (number(0x1C, 4), number(0x2A, 2), number(0x2C, 2))
    sections, section_entry, section_count = (number(0x28, 8), number(0x3A, 2), number(0x3C, 2)) if wide else \
        (number(0x20, 4), number(0x2E, 2), number(0x30, 2))
    if table + entry * count > len(data) or sections + section_entry * section_count > len(data):
        return False
    for k in range(count):  # each segment's bytes in the file: p_offset and p_filesz
        start = table + k * entry
        offset, size = (number(start + 8, 8), number(start + 32, 8)) if wide else \
            (number(start + 4, 4), number(start + 16, 4))
        if offset + size > len(data):
            return False
    return True


def _trusted_file(library: Path, identity: str) -> bool:
    """Checks made before a library is opened (opening runs its constructors): a regular file of
    ours, writable by nobody else, whole, that carries the identity we expect."""
    if private_file_problem(library) is not None:
        return False
    try:
        data = library.read_bytes()
    except OSError:
        return False
    return _whole_elf(data) and identity.encode() in data


def _open_checked(library: Path, identity: str):
    """The opened library if it is the one we expect (checked before and after opening), else None."""
    if not _trusted_file(library, identity):
        return None
    try:
        handle = ctypes.CDLL(str(library))
        identify = handle.irb140_identity
    except (OSError, AttributeError):
        return None
    identify.argtypes, identify.restype = [], ctypes.c_char_p
    says = identify()
    return handle if says == identity.encode() else None


def compile_library(source: str | Sequence[str] | Callable[[], str | Sequence[str]], directory: Path | None = None,
                    key: str | None = None, flags: Sequence[str] = ()):
    """Build C source into a shared library once, cached, and open it after checking its identity.

    The cache key is a hash of source, flags, compiler and processor; ``key`` stands for the source
    in that hash when the caller has a cheaper statement of what the source will be (a fingerprint
    of the model and of the generator); ``source`` may then be a function that writes it, called
    only when the library must be built, so a cached library is found without generating its code.
    The library carries that hash as its identity, checked before it is opened (a file without it
    is never opened, so a foreign library's code never runs) and after (a library of another model
    or a damaged one is rebuilt). The cache folder must be ours and writable only by us; where it
    is not, or cannot be written, the library is built in a private temporary folder for this
    process only, with a warning. Tries with OpenMP first, then its SIMD loops alone (no threads),
    then neither. A library is written under
    a temporary name and renamed, so a half-built file is never loaded.

    Parameters
    ----------
    source : str, sequence of str, or callable
        The C source (several translation units, compiled in parallel and linked, as a sequence),
        or a function returning it.
    directory : pathlib.Path, optional
        The cache folder (default the model cache's ``native`` folder).
    key : str, optional
        Stands for the source in the cache key.
    flags : sequence of str
        Compiler options after :data:`C_FLAGS` (the last ``-O`` wins), part of the cache key.

    Returns
    -------
    ctypes.CDLL

    Raises
    ------
    CompilerMissing
        When no compiler works or the library cannot be built or put in place.

    Examples
    --------
    >>> import tempfile
    >>> library = compile_library("double twice(double x) { return 2 * x; }", Path(tempfile.mkdtemp()))
    >>> library.twice.restype, library.twice.argtypes = ctypes.c_double, [ctypes.c_double]
    >>> library.twice(21.0)
    42.0
    """
    return _cached_build(source, Path(directory or cache_dir() / "compiled"), key, tuple(flags), _open_checked, "irb140")


def _cached_build(source: str | Sequence[str] | Callable, directory: Path, key: str | None, flags: tuple[str, ...],
                  opener: Callable, stem: str) -> Any:
    """What :func:`compile_library` does, for any kind of library: ``opener(path, identity)``
    opens a built file after checking it (None when it is not the one expected)."""
    compiler = find_compiler()
    if compiler is None:
        raise CompilerMissing("no C compiler found (set CC, or install gcc)")
    if key is None and callable(source):
        source = source()
    identity = library_identity((_joined(source) if key is None else key) + " ".join(flags), compiler)

    def full_source() -> list[str]:
        units = source() if callable(source) else source
        units = [units] if isinstance(units, str) else list(units)
        return [units[0] + "\n" + _identity_source(identity)] + units[1:]

    problem = private_folder_problem(directory)
    if problem is not None:
        warnings.warn(f"not caching the compiled library: {problem}; building it privately", stacklevel=4)
        with tempfile.TemporaryDirectory(prefix="irb140-compiled-") as private:
            # stays mapped once opened
            return _build(full_source(), compiler, Path(private) / "library.so", identity, flags, opener)
    library = directory / f"{stem}_{identity.rsplit(':', 1)[1]}.so"
    if os.path.lexists(library):
        handle = opener(library, identity)
        if handle is not None:
            return handle
        with contextlib.suppress(OSError):
            library.unlink()  # not ours, another model's, or damaged: build it again
    return _build(full_source(), compiler, library, identity, flags, opener)


BUILD_PREFIX = ".build."  # work folders: .build.<pid>.<random>, removed by the next build once <pid> is gone


def remove_stale_builds(directory: Path):
    """Delete the work folders of builds whose process no longer runs.

    A build killed by SIGKILL, SIGTERM or SIGHUP mid-way runs none of Python's clean-up.

    Parameters
    ----------
    directory : pathlib.Path
        The cache folder.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / f"{BUILD_PREFIX}999999999.x").mkdir()
    >>> remove_stale_builds(folder); list(folder.iterdir())
    []
    """
    with contextlib.suppress(OSError):
        for entry in directory.iterdir():
            parts = entry.name[len(BUILD_PREFIX):].split(".")
            if (entry.name.startswith(BUILD_PREFIX) and parts[0].isdigit() and int(parts[0]) != os.getpid()
                    and not process_alive(int(parts[0])) and entry.is_dir() and not entry.is_symlink()):
                shutil.rmtree(entry, ignore_errors=True)


def _joined(source) -> str:
    """The text a source stands for in the cache key: one unit, or several one after the other."""
    return source if isinstance(source, str) else "\n".join(source)


def _compile_units(compiler: str, options: list[str], units: list[Path], built: Path, environment: dict):
    """Compile translation units side by side (one process per core) and link them into ``built``:
    a model's largest functions compile in parallel. The largest units start first and a core is
    given the next unit as soon as its compiler ends, so no core idles while units are left.
    Returns the first failure's messages, or None."""
    if len(units) == 1:
        return _run_compilers([[compiler, *options, "-o", str(built), str(units[0]), "-lm"]], built.parent, environment)
    compile_only = [option for option in options if option != "-shared"]
    largest_first = sorted(units, key=lambda unit: unit.stat().st_size, reverse=True)
    failure = _run_compilers([[compiler, *compile_only, "-c", "-o", str(unit.with_suffix(".o")), str(unit)]
                              for unit in largest_first], built.parent, environment)
    if failure is not None:
        return failure
    return _run_compilers([[compiler, *options, "-o", str(built), *(str(unit.with_suffix(".o")) for unit in units),
                            "-lm"]], built.parent, environment)


def _run_compilers(commands: list[list[str]], work: Path, environment: dict) -> str | None:
    """Run compiler commands in order, as many at once as there are cores; the first to fail stops
    the rest. Each runs in a process group of its own, so that stopping it (a failure elsewhere,
    Ctrl-C) stops the compiler proper that gcc's driver started too. Returns the failure's
    messages (the end of its stderr, kept in a file: a full pipe would stall the compiler), or None."""
    pending = list(reversed(commands))  # popped from the end: in the order given
    running: dict = {}  # process -> its messages' file
    failure = None
    try:
        while failure is None and (pending or running):
            while pending and len(running) < max(1, os.cpu_count() or 1):
                errors = work / f"compiler_{len(pending)}.err"
                with open(errors, "w") as stream:
                    process = subprocess.Popen(pending.pop(), stdout=subprocess.DEVNULL, stderr=stream,
                                               env=environment, start_new_session=True)
                running[process] = errors
            finished = [process for process in running if process.poll() is not None]
            if not finished:
                time.sleep(0.02)
            for process in finished:
                errors = running.pop(process)
                if process.returncode != 0 and failure is None:
                    failure = errors.read_text(errors="replace").strip()[-500:] or f"exit status {process.returncode}"
    finally:  # failed or interrupted: no compiler left running
        for process in running:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    return failure


def _build(source: list[str], compiler: str, library: Path, identity: str, flags: tuple[str, ...], opener: Callable):
    """Compile the translation units ``source`` into ``library``. Everything the build writes, the
    compiler's own temporaries too (TMPDIR), stays in one work folder beside the library, named
    after this process, so that a build killed at any point leaves nothing the next one does not
    remove."""
    remove_stale_builds(library.parent)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=f"{BUILD_PREFIX}{os.getpid()}.") as work:
        units = []
        for k, text in enumerate(source):
            units.append(Path(work) / ("generated.c" if k == 0 else f"generated_{k}.c"))
            units[-1].write_text(text)
        built = Path(work) / library.name
        environment = {**os.environ, "TMPDIR": work}
        errors = []
        for extra in (["-fopenmp"], ["-fopenmp-simd"], []):  # threads and SIMD; SIMD only; neither
            failure = _compile_units(compiler, [*C_FLAGS, *flags, *extra], units, built, environment)
            if failure is not None:
                errors.append(failure)
                continue
            if not built.is_file():
                errors.append(f"{compiler} reported success but wrote no library")
                continue
            try:
                os.replace(built, library)
            except OSError as error:  # a folder or another file nobody may replace at the library's path
                raise CompilerMissing(f"cannot put the built library at {library} ({error.strerror or error}); "
                                      "remove what is there") from None
            handle = opener(library, identity)  # only a library that loads is kept
            if handle is not None:
                return handle
            errors.append(f"the built library did not load or did not carry its identity {identity}")
            library.unlink(missing_ok=True)
    raise CompilerMissing(f"{compiler} could not build the generated code: {errors[-1]}")


def load_single(handle, name: str, inputs: int, n: int, shape: tuple[int, ...], scalars: int = 0,
                extra: int = 0) -> Callable:
    """A Python function calling ``name_single(in, [scalars,] out)`` of an opened library for one sample.

    ``inputs`` float64 arrays of shape (n,) are packed one after the other in ``in``, then
    ``scalars`` doubles; the result of ``shape`` is read from ``out``. The inputs are copied into a
    buffer made once, whose address is known, and the result out of another: each
    ``ndarray.ctypes.data`` costs about 1.5 us here, a bare ctypes call 0.5 us. The buffers are per
    thread, so that threads calling the same function never share one.

    Parameters
    ----------
    handle : ctypes.CDLL
        From :func:`compile_library`.
    name : str
        The C function, without ``_single``.
    inputs : int
        How many (n,) arrays.
    n : int
        The number of joints.
    shape : tuple of int
        The output's shape.
    scalars : int
        Doubles passed after the arrays (RK4's step).
    extra : int
        The length of one more array after the ``inputs`` (the drive parameters), 0 for none.

    Returns
    -------
    callable
        It returns None when the C code reports a bad input (non-zero), else a new array.

    Examples
    --------
    >>> import tempfile
    >>> source = "long twice_single(const double *in, double *out) { out[0] = 2 * in[0]; out[1] = 2 * in[1]; return 0; }"
    >>> twice = load_single(compile_library(source, Path(tempfile.mkdtemp())), "twice", 1, 2, (2,))
    >>> twice(np.array([1.0, 2.0])).tolist()
    [2.0, 4.0]
    """
    function = getattr(handle, f"{name}_single")
    function.argtypes = [ctypes.c_void_p] + [ctypes.c_double] * scalars + [ctypes.c_void_p]
    function.restype = ctypes.c_long
    buffers = threading.local()

    def call(*arrays):
        if not hasattr(buffers, "packed"):
            buffers.packed, buffers.out = np.empty(inputs * n + extra), np.empty(shape)
            buffers.addresses = (ctypes.c_void_p(buffers.packed.ctypes.data), ctypes.c_void_p(buffers.out.ctypes.data))
            buffers.views = [buffers.packed[k * n:(k + 1) * n] for k in range(inputs)]
            if extra:
                buffers.views.append(buffers.packed[inputs * n:])
        for view, array in zip(buffers.views, arrays):
            view[:] = array
        packed, out = buffers.addresses
        code = function(packed, *arrays[inputs + bool(extra):], out)
        if code == NO_MEMORY:
            raise MemoryError(f"{name}: the compiled function could not allocate its work space")
        return None if code else buffers.out.copy()

    return call


def load_compiled(handle, name: str, inputs: int, n: int, shape: tuple[int, ...]) -> Callable:
    """A Python function calling a batch function of an opened library on float64 arrays.

    Inputs of shape (n,) go through :func:`load_single`; (n, N) batches through the batch entry.

    Parameters
    ----------
    handle : ctypes.CDLL
        From :func:`compile_library`.
    name : str
        The C function (``name`` and ``name_single`` must exist).
    inputs : int
        How many (n,) or (n, N) arrays it takes.
    n : int
        The number of joints.
    shape : tuple of int
        One sample's output shape.

    Returns
    -------
    callable
        It returns None when an input holds NaN or infinity (the caller then says which).

    Examples
    --------
    Not run here (it needs a generated library); :meth:`DynamicsModel.numeric` with
    ``backend="c"`` builds them.
    """
    batch_function = getattr(handle, name)
    batch_function.argtypes = [ctypes.c_void_p] * (inputs + 1) + [ctypes.c_long]
    batch_function.restype = ctypes.c_long
    single = load_single(handle, name, inputs, n, shape)

    def call(*arrays):
        if arrays[0].ndim == 1:
            return single(*arrays)
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]
        out = np.empty(shape + arrays[0].shape[1:])
        bad = batch_function(*[a.ctypes.data for a in arrays], out.ctypes.data, arrays[0].shape[1])
        if bad == NO_MEMORY:
            raise MemoryError(f"{name}: the compiled function could not allocate its work space")
        return None if bad else out

    return call


SINGLE_CALL_SOURCE = Path(__file__).with_name("single_call.c")


def _extension_flags(numpy: bool = True) -> tuple[str, ...] | None:
    """The include flags for CPython's headers (and NumPy's), or None when one is missing."""
    python = sysconfig.get_paths().get("include") or ""
    if not Path(python, "Python.h").is_file():
        return None
    if not numpy:
        return (f"-I{python}",)
    numpy_include = np.get_include()
    if not Path(numpy_include, "numpy", "arrayobject.h").is_file():
        return None
    return (f"-I{python}", f"-I{numpy_include}")


def _import_checked(library: Path, identity: str, name: str):
    """The extension module ``name`` in ``library`` if it is the one expected (checked before and
    after loading, as :func:`compile_library` checks a library), else None."""
    if not _trusted_file(library, identity):
        return None
    loader = importlib.machinery.ExtensionFileLoader(name, str(library))
    try:
        module = importlib.util.module_from_spec(importlib.util.spec_from_file_location(name, library, loader=loader))
        loader.exec_module(module)
    except ImportError:
        return None
    return module if getattr(module, "identity", None) == identity else None


@functools.lru_cache(maxsize=1)  # an extension, once loaded, stays for the process
def single_call_module():
    """The small CPython extension that calls a compiled ``name_single`` function with no ctypes
    costs, built once per Python, NumPy and processor and kept in the cache like a model's library.

    Returns
    -------
    module or None
        None where Python's or NumPy's C headers, or a compiler, are missing, or the build fails:
        one-state calls then go through ctypes (:func:`load_single`), about 3 us slower.

    Examples
    --------
    >>> module = single_call_module()
    >>> module is None or module.identity.startswith("irb140-compiled-dynamics:")
    True
    """
    return python_extension(SINGLE_CALL_SOURCE.read_text(), "irb140_single_call", "irb140-single-call", numpy=True)


def python_extension(source: str, name: str, stem: str, numpy: bool = False):
    """A CPython extension module built from C source once per Python (and NumPy) and processor,
    kept in the cache like a model's library and identity-checked before and after it is loaded
    (the source declares ``extern const char irb140_identity_text[]`` and exposes it as the module's
    ``identity``).

    Parameters
    ----------
    source : str
        The C source of module ``name``.
    name : str
        The module's name (its ``PyInit_<name>``).
    stem : str
        The start of the cached file's name.
    numpy : bool
        Whether it needs NumPy's headers too.

    Returns
    -------
    module or None
        None where Python's (or NumPy's) C headers or a compiler are missing, or the build fails.

    Examples
    --------
    >>> module = python_extension(SINGLE_CALL_SOURCE.read_text(), "irb140_single_call", "irb140-single-call", True)
    >>> module is None or module.__name__ == "irb140_single_call"
    True
    """
    flags = _extension_flags(numpy)
    if flags is None:
        return None
    try:
        return _cached_build(source, cache_dir() / "compiled", source + sys.version + (np.__version__ if numpy else ""),
                             flags, lambda library, identity: _import_checked(library, identity, name), stem)
    except CompilerMissing:
        return None


def single_call(handle, name: str, lengths: tuple[int, ...], shape: tuple[int, ...], step: bool = False):
    """A fast caller of ``name_single`` in an opened library, or None without the extension.

    The caller takes float64, 1-D, C-contiguous arrays of the given lengths (and, with ``step``,
    a float after them) and returns a new array of ``shape``; for anything else, or an input the
    C code reports as bad, it returns None, so that the checked route can answer.

    Parameters
    ----------
    handle : ctypes.CDLL
        From :func:`compile_library` (kept loaded by the caller).
    name : str
        The C function, without ``_single``.
    lengths : tuple of int
        The length of each input array.
    shape : tuple of int
        The output's shape.
    step : bool
        A double (RK4's step) follows the arrays.

    Returns
    -------
    callable or None

    Examples
    --------
    >>> import tempfile
    >>> source = "long twice_single(const double *in, double *out) { out[0] = 2 * in[0]; out[1] = 2 * in[1]; return 0; }"
    >>> twice = single_call(compile_library(source, Path(tempfile.mkdtemp())), "twice", (2,), (2,))
    >>> if twice is not None:  # None where the extension cannot be built
    ...     assert twice(np.array([1.0, 2.0])).tolist() == [2.0, 4.0]
    ...     assert twice([1.0, 2.0]) is None  # not an array: the checked route answers
    """
    module = single_call_module()
    if module is None:
        return None
    address = ctypes.cast(getattr(handle, f"{name}_single"), ctypes.c_void_p).value
    return module.make(handle, address, tuple(lengths), step, tuple(shape))


__all__ = ["BUILD_PREFIX", "C_FLAGS", "CompilerMissing", "compile_library", "NO_MEMORY", "find_compiler", "library_identity",
           "load_compiled", "load_single", "python_extension", "remove_stale_builds", "single_call", "single_call_module",
           "SINGLE_CALL_SOURCE"]
