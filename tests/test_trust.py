"""Trust boundaries of generated code and written files: nothing from outside becomes running code,
the compiled cache opens only its own libraries, and files keep the modes users expect."""

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import sympy as sp

from irb140.codegen import c_source, expression_program, numpy_source
from irb140.files import atomic_open, write_json

HAS_CC = any(subprocess.run(["sh", "-c", f"command -v {c}"], capture_output=True).returncode == 0
             for c in ("cc", "gcc"))
needs_cc = pytest.mark.skipif(not HAS_CC, reason="no C compiler (apt install gcc)")


@pytest.mark.parametrize("name", ["__import__('os').system('touch MARKER')",
                                  '({ extern int system(const char*); system("touch MARKER"); 0; })', "qd1 + x"])
def test_code_generation_refuses_symbols_that_are_not_its_inputs(name):
    q = sp.symbols("q1:3", real=True)
    with pytest.raises(ValueError, match="not inputs of q for 2 joints"):
        expression_program([sp.cos(q[0]) * sp.Symbol(name)], q)
    program = expression_program([sp.cos(q[0])], q)  # one that passed, given a foreign symbol afterwards
    program = type(program)(program.inputs, program.definitions, (program.outputs[0] * sp.Symbol(name),), program.trig)
    for source in (numpy_source, c_source):
        with pytest.raises(ValueError, match="not inputs of q for 2 joints"):
            source("G", program, 2, (1,))


@pytest.mark.parametrize("name", ["c1", "s2", "x0", "p0", "r3"])
def test_a_models_expression_may_not_use_the_names_code_generation_gives_its_own_values(name):
    """Symbol('c1') in a model once compiled as cos q1: generation's internal names are not inputs."""
    from irb140.dynamics_model import DynamicsModel
    from irb140.arms import planar_2link
    from irb140.derivation import derive
    model = derive(planar_2link(), simplify="none")
    forged = DynamicsModel(model.robot, "none", model.q, model.qd, model.qdd, model.M, model.Cqd,
                           sp.Matrix([model.G[0] + sp.Symbol(name), model.G[1]]))
    with pytest.raises(ValueError, match=rf"uses \['{name}'\], which are not inputs of q for 2 joints"):
        forged.numeric()


ROBOTS = {"two": "planar_2link()", "one": "random_chain(1, seed=3)"}


def compiled_tau(cache, robot="two", env=None):
    """Run the compiled tau in a fresh process (a library is opened once per process)."""
    script = textwrap.dedent(f"""
        import warnings, numpy as np
        from irb140.cache import load_or_derive
        from irb140.arms import planar_2link, random_chain
        model = load_or_derive({ROBOTS[robot]})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            compiled = model.numeric("c")
        q = np.linspace(-1, 1, 3 * model.dof).reshape(3, model.dof)
        print(compiled.backend, np.abs(compiled.tau(*q) - model.numeric().tau(*q)).max(), len(caught))
        for w in caught: print("warning:", w.message)
    """)
    environment = {**os.environ, "IRB140_CACHE_DIR": str(cache), **(env or {})}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=environment,
                            timeout=300, cwd=cache if Path(cache).is_dir() else None)
    assert result.returncode == 0, f"the process died ({result.returncode}): {result.stderr[-2000:]}"
    backend, error, warned = result.stdout.split("\n")[0].split()
    return backend, float(error), result.stdout


def libraries(cache):
    return sorted((Path(cache) / "compiled").glob("irb140_*.so"))


FOREIGN = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) { FILE *f = fopen("MARKER", "w"); if (f) fclose(f); }
long tau(const double *q, const double *qd, const double *qdd, double *out, long count) {
    for (long k = 0; k < 2 * count; ++k) out[k] = 42; return 0; }
long tau_single(const double *in, double *out) { out[0] = out[1] = 42; return 0; }
"""


@needs_cc
def test_a_foreign_library_at_the_cached_path_is_never_opened(tmp_path):
    backend, error, _ = compiled_tau(tmp_path)
    assert backend == "c" and error < 1e-12
    [library] = libraries(tmp_path)
    source = tmp_path / "foreign.c"
    source.write_text(FOREIGN)
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    backend, error, _ = compiled_tau(tmp_path)
    assert backend == "c" and error < 1e-12, "the torques came from the foreign library"
    assert not (tmp_path / "MARKER").exists(), "the foreign library's constructor ran"
    assert b"irb140-compiled-dynamics:" in library.read_bytes()  # rebuilt in its place


@needs_cc
def test_the_one_state_extension_loads_only_a_file_that_carries_its_identity(tmp_path, monkeypatch):
    from irb140.native import _import_checked, single_call_module
    monkeypatch.chdir(tmp_path)  # where the foreign constructor would leave its MARKER
    module = single_call_module()
    if module is None:
        pytest.skip("no Python or NumPy C headers here")
    source = tmp_path / "foreign.c"
    source.write_text(FOREIGN)
    foreign = tmp_path / "irb140_foreign.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(foreign), str(source)], check=True)
    assert _import_checked(foreign, module.identity, "irb140_single_call") is None
    assert not (tmp_path / "MARKER").exists(), "the foreign library's constructor ran"
    copy = tmp_path / "copy.so"
    copy.write_bytes(Path(module.__file__).read_bytes())
    copy.chmod(0o644)
    assert _import_checked(copy, module.identity.replace(":", ":0", 1), "irb140_single_call") is None  # another identity
    copy.chmod(0o666)
    assert _import_checked(copy, module.identity, "irb140_single_call") is None  # writable by others: not trusted


@needs_cc
def test_another_models_or_a_truncated_library_is_rebuilt(tmp_path):
    compiled_tau(tmp_path, "one")
    [one] = libraries(tmp_path)
    compiled_tau(tmp_path, "two")
    two = [p for p in libraries(tmp_path) if p != one][0]
    one.write_bytes(two.read_bytes())  # another model's library at the 1-link key: it would crash
    backend, error, _ = compiled_tau(tmp_path, "one")
    assert backend == "c" and error < 1e-12
    size = one.stat().st_size
    whole = one.read_bytes()
    kept_identity = whole.index(b"irb140-compiled-dynamics:") + 64  # cut short, its identity still in it
    for cut in (size // 2, kept_identity):
        one.write_bytes(whole[:cut])
        backend, error, _ = compiled_tau(tmp_path, "one")  # opened, it would end the process (SIGBUS)
        assert backend == "c" and error < 1e-12 and one.stat().st_size == size


@needs_cc
def test_the_cache_hits_across_processes(tmp_path):
    for seed in ("1", "2", "3"):
        compiled_tau(tmp_path, env={"PYTHONHASHSEED": seed})
    assert len(libraries(tmp_path)) == 1


@needs_cc
def test_a_cache_folder_others_can_write_is_not_used(tmp_path):
    (tmp_path / "compiled").mkdir()
    (tmp_path / "compiled").chmod(0o777)
    backend, error, output = compiled_tau(tmp_path)
    assert backend == "c" and error < 1e-12
    assert "is writable by group or others" in output and libraries(tmp_path) == []


@needs_cc
def test_an_unwritable_cache_still_gives_the_compiled_backend(tmp_path):
    cache = "/proc/irb140-cache-test" if os.geteuid() == 0 else tmp_path / "ro"
    if os.geteuid() != 0:
        cache.mkdir(mode=0o555)
    backend, error, output = compiled_tau(cache)
    assert backend == "c" and error < 1e-12 and "not caching the compiled library" in output


# --- files ----------------------------------------------------------------------------------------

def mode(path):
    return stat.S_IMODE(path.stat().st_mode)


def test_new_files_get_the_umask_mode_and_rewritten_ones_keep_theirs(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_json(tmp_path / "new.json", {"a": 1})
        assert mode(path) == 0o644
        path.chmod(0o640)
        write_json(path, {"a": 2})
        assert mode(path) == 0o640
    finally:
        os.umask(old)


def test_stale_temporaries_of_a_killed_writer_are_removed(tmp_path):
    target = tmp_path / "model.json"
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    stale = tmp_path / f".model.json.{writer.pid}.abc123.tmp"
    stale.write_text("half a fi")
    live = tmp_path / f".model.json.{os.getppid()}.def456.tmp"  # a writer still running
    live.write_text("being written")
    writer.kill()
    writer.wait()
    write_json(target, {"ok": True})
    assert not stale.exists() and live.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "model.json"]


def test_impossible_targets_get_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="empty file name"):
        with atomic_open(""):
            pass
    with pytest.raises(IsADirectoryError, match="is a directory; give a file name inside it"):
        write_json(tmp_path, {})
    assert list(tmp_path.iterdir()) == []


@needs_cc
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT], ids=["SIGKILL", "SIGTERM", "SIGINT"])
def test_a_build_killed_midway_leaves_nothing_behind_after_the_next_build(tmp_path, how):
    cache, scratch = tmp_path / "cache", tmp_path / "tmp"
    scratch.mkdir()
    script = "from irb140.cache import load_or_derive; from irb140.arms import datasheet; " \
             "load_or_derive(datasheet()).numeric('c')"
    builder = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.DEVNULL,
                               env={**os.environ, "IRB140_CACHE_DIR": str(cache), "TMPDIR": str(scratch)})
    deadline = time.monotonic() + 120
    while not list((cache / "compiled").glob(".build.*/generated.c")) and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)  # the compiler is at work
    builder.send_signal(how)
    builder.wait(timeout=60)
    assert builder.returncode != 0, "the build finished before the signal: nothing was tested"
    assert list(scratch.iterdir()) == [], "the compiler's temporaries went to TMPDIR"
    backend, error, _ = compiled_tau(cache)  # the next build, of another model
    assert backend == "c" and error < 1e-12
    assert [p.name for p in (cache / "compiled").iterdir() if not p.name.endswith(".so")] == []


@needs_cc
def test_a_folder_at_the_librarys_path_or_a_compiler_that_writes_nothing_falls_back_to_numpy(tmp_path):
    backend, _, _ = compiled_tau(tmp_path)
    (library,) = libraries(tmp_path)
    library.unlink()
    library.mkdir()  # what a path of the library's name can hold instead
    backend, error, output = compiled_tau(tmp_path)
    assert backend == "numpy" and error < 1e-12 and "cannot put the built library" in output, output
    silent = tmp_path / "silent-cc"
    silent.write_text("#!/bin/sh\nexit 0\n")
    silent.chmod(0o755)
    backend, error, output = compiled_tau(tmp_path / "other", env={"CC": str(silent)})
    assert backend == "numpy" and error < 1e-12 and "reported success but wrote no library" in output, output


WARM = """
import json, sys
from irb140.cache import load_or_derive
from irb140.arms import planar_2link
model = load_or_derive(planar_2link(l1=sys.argv[1]))
compiled = model.numeric("c")
print(json.dumps({"backend": compiled.backend, "generated": sorted(compiled.sources),
                  "counts": compiled.operation_counts, "tau": compiled.tau([0.3, 0.2], [0.1, 0.4], [1.0, 2.0]).tolist()}))
"""


def warm_run(cache, l1="1"):
    result = subprocess.run([sys.executable, "-c", WARM, l1], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "IRB140_CACHE_DIR": str(cache)})
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout.strip().splitlines()[-1])


@needs_cc
def test_a_cached_library_is_found_without_generating_its_code(tmp_path):
    cold = warm_run(tmp_path)
    assert cold["backend"] == "c" and cold["generated"] == ["c"]  # built: its code was generated
    warm = warm_run(tmp_path)  # a new process, the cache warm: the library is named by the model's fingerprint
    assert warm["backend"] == "c" and warm["generated"] == [], "the source was generated again"
    assert warm["counts"] == cold["counts"] and warm["tau"] == cold["tau"]
    assert len(libraries(tmp_path)) == 1
    other = warm_run(tmp_path, l1="2")  # another robot: another fingerprint, its own library
    assert other["tau"] != cold["tau"] and len(libraries(tmp_path)) == 2
