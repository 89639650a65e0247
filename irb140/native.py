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
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

from .files import cache_dir, private_file_problem, private_folder_problem, process_alive

# -ffast-math lets the compiler reorder sums (results move at the 1e-16 level) and call glibc's
# vector sin/cos; inputs are checked with finite_bits, since it also assumes no NaN or infinity.
# -march=native: the library is built for this processor (its flags are part of the cache key).
C_FLAGS = ("-O3", "-march=native", "-ffast-math", "-fPIC", "-shared", "-Werror=implicit-function-declaration")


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
    """The C compiler to use: ``$CC``, else ``cc``, ``gcc`` or ``clang`` from PATH."""
    for candidate in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


class CompilerMissing(RuntimeError):
    """The compiled backend is not available: no working C compiler, or its library could not be
    built or put in place (callers fall back to NumPy with a warning)."""


def library_identity(source: str, compiler: str) -> str:
    """What a compiled library must say it is: a hash of its source, flags, compiler and processor."""
    key = hashlib.sha256((source + " ".join(C_FLAGS) + compiler + _processor()).encode()).hexdigest()[:24]
    return f"irb140-compiled-dynamics:{key}"


def _identity_source(identity: str) -> str:
    return (f'const char irb140_identity_text[] = "{identity}";\n'
            "const char *irb140_identity(void) { return irb140_identity_text; }\n")


def _trusted_file(library: Path, identity: str) -> bool:
    """Checks made before a library is opened (opening runs its constructors): a regular file of
    ours, writable by nobody else, that carries the identity we expect."""
    if private_file_problem(library) is not None:
        return False
    try:
        return identity.encode() in library.read_bytes()
    except OSError:
        return False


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


def compile_library(source: str | Callable[[], str], directory: Path | None = None, key: str | None = None):
    """Build ``source`` into a shared library once, cached by a hash of source, flags, compiler and
    processor; returns the opened library (a ``ctypes.CDLL``).

    ``key`` stands for the source in that hash when the caller has a cheaper statement of what the
    source will be (a fingerprint of the model and of the generator); ``source`` may then be a
    function that writes it, called only when the library must be built, so a cached library is
    found without generating its code.

    The library carries that hash as its identity, checked before it is opened (a file without it
    is never opened, so a foreign library's code never runs) and after (a library of another
    model or a damaged one is rebuilt). The cache folder must be ours and writable only by us;
    where it is not, or cannot be written, the library is built in a private temporary folder for
    this process only, with a warning. Tries with OpenMP first, then without. A library is
    written under a temporary name and renamed, so a half-built file is never loaded.
    """
    compiler = find_compiler()
    if compiler is None:
        raise CompilerMissing("no C compiler found (set CC, or install gcc)")
    if key is None and callable(source):
        source = source()
    identity = library_identity(source if key is None else key, compiler)

    def full_source() -> str:
        return (source() if callable(source) else source) + "\n" + _identity_source(identity)

    directory = Path(directory or cache_dir() / "compiled")
    problem = private_folder_problem(directory)
    if problem is not None:
        warnings.warn(f"not caching the compiled library: {problem}; building it privately", stacklevel=3)
        with tempfile.TemporaryDirectory(prefix="irb140-compiled-") as private:
            return _build(full_source(), compiler, Path(private) / "library.so", identity)  # stays mapped once opened
    library = directory / f"irb140_{identity.rsplit(':', 1)[1]}.so"
    if os.path.lexists(library):
        handle = _open_checked(library, identity)
        if handle is not None:
            return handle
        with contextlib.suppress(OSError):
            library.unlink()  # not ours, another model's, or damaged: build it again
    return _build(full_source(), compiler, library, identity)


BUILD_PREFIX = ".build."  # work folders: .build.<pid>.<random>, removed by the next build once <pid> is gone


def remove_stale_builds(directory: Path):
    """Delete the work folders of builds whose process no longer runs (killed by SIGKILL,
    SIGTERM or SIGHUP mid-build, none of which runs Python's clean-up)."""
    with contextlib.suppress(OSError):
        for entry in directory.iterdir():
            parts = entry.name[len(BUILD_PREFIX):].split(".")
            if (entry.name.startswith(BUILD_PREFIX) and parts[0].isdigit() and int(parts[0]) != os.getpid()
                    and not process_alive(int(parts[0])) and entry.is_dir() and not entry.is_symlink()):
                shutil.rmtree(entry, ignore_errors=True)


def _build(source: str, compiler: str, library: Path, identity: str):
    """Compile ``source`` into ``library``. Everything the build writes, the compiler's own
    temporaries too (TMPDIR), stays in one work folder beside the library, named after this
    process, so that a build killed at any point leaves nothing the next one does not remove."""
    remove_stale_builds(library.parent)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=f"{BUILD_PREFIX}{os.getpid()}.") as work:
        source_file = Path(work) / "generated.c"
        source_file.write_text(source)
        built = Path(work) / library.name
        environment = {**os.environ, "TMPDIR": work}
        errors = []
        for extra in (["-fopenmp"], []):
            result = subprocess.run([compiler, *C_FLAGS, *extra, "-o", str(built), str(source_file), "-lm"],
                                    capture_output=True, text=True, env=environment)
            if result.returncode != 0:
                errors.append(result.stderr.strip()[-500:])
                continue
            if not built.is_file():
                errors.append(f"{compiler} reported success but wrote no library")
                continue
            try:
                os.replace(built, library)
            except OSError as error:  # a folder or another file nobody may replace at the library's path
                raise CompilerMissing(f"cannot put the built library at {library} ({error.strerror or error}); "
                                      "remove what is there") from None
            handle = _open_checked(library, identity)  # only a library that loads is kept
            if handle is not None:
                return handle
            errors.append(f"the built library did not load or did not carry its identity {identity}")
            library.unlink(missing_ok=True)
    raise CompilerMissing(f"{compiler} could not build the generated code: {errors[-1]}")


def load_single(handle, name: str, inputs: int, n: int, shape: tuple[int, ...], scalars: int = 0) -> Callable:
    """A Python function calling ``name_single(in, [scalars,] out)`` from the opened library
    ``handle`` for one sample: ``inputs`` float64 arrays of shape (n,) packed one after the other
    in ``in``, then ``scalars`` doubles, the result of ``shape`` read from ``out``. It returns None
    when the C code reports a bad input (non-zero), else a new array.

    The inputs are copied into a buffer made once, whose address is known, and the result out of
    another: each ``ndarray.ctypes.data`` costs about 1.5 us here, a bare ctypes call 0.5 us.
    The buffers are per thread, so that threads calling the same function never share one.
    """
    function = getattr(handle, f"{name}_single")
    function.argtypes = [ctypes.c_void_p] + [ctypes.c_double] * scalars + [ctypes.c_void_p]
    function.restype = ctypes.c_long
    buffers = threading.local()

    def call(*arrays):
        if not hasattr(buffers, "packed"):
            buffers.packed, buffers.out = np.empty(inputs * n), np.empty(shape)
            buffers.addresses = (ctypes.c_void_p(buffers.packed.ctypes.data), ctypes.c_void_p(buffers.out.ctypes.data))
            buffers.views = [buffers.packed[k * n:(k + 1) * n] for k in range(inputs)]
        for view, array in zip(buffers.views, arrays):
            view[:] = array
        packed, out = buffers.addresses
        return None if function(packed, *arrays[inputs:], out) else buffers.out.copy()

    return call


def load_compiled(handle, name: str, inputs: int, n: int, shape: tuple[int, ...]) -> Callable:
    """A Python function calling ``name`` from the opened library ``handle`` on float64 arrays of
    shape (n,) (through :func:`load_single`) or (n, N); it returns None when an input holds NaN or
    infinity (the caller then says which)."""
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
        return None if bad else out

    return call


__all__ = ["BUILD_PREFIX", "C_FLAGS", "CompilerMissing", "compile_library", "find_compiler", "library_identity",
           "load_compiled", "load_single", "remove_stale_builds"]
