"""The sandboxed side of grading: runs one student's answer cells and answers the grader's calls.

The grader (:mod:`irb140.exercises.sandbox`) starts this file as a script inside a bubblewrap
sandbox (its own user, no network, a throwaway ``/tmp``, the package's forbidden modules left
out) and talks to it over its standard input and output:

* frames are a 4-byte big-endian length and a payload; the grader's are pickles (this side trusts
  the grader), this side's are JSON (the grader trusts nothing that comes back: it reads numbers,
  text and lists only, :func:`encode` below and ``sandbox.decode`` there);
* the first frame is the setup: the package modules and functions this exercise may not use,
  the lesson's import statements, what to prepare before any student code runs (a cluster's
  client, a model's functions), and resource limits;
* then requests, each answered by one frame: ``run`` (a fresh namespace with the grader's
  inputs, then the answer cells), ``call`` (the student's function on the grader's arguments),
  ``get`` (the values the answer cell defined).

Before the first student line runs, the guard of ``guard.c`` is installed (in the cluster's
engines too, where an exercise has one): a C audit hook, which no Python code can remove or reach,
and a seccomp filter that makes new processes impossible. The hook refuses imports and reads of
the forbidden modules, running their code or the package's generated code, ctypes, code objects
built by hand, unmarshalled code that is not the library pyc file just opened, and the garbage
collector's object lists; and it sends the grader, as they happen, every piece of source the
student's code compiles (``exec`` of a pasted copy of the package is then compared with the
package by the grader) and every forbidden use it refused.

This file imports nothing of the package at its top, so that running it loads no checker and no
forbidden module; it is not part of the public API.
"""

import io
import json
import os
import pickle
import resource
import struct
import sys
import threading
import traceback
import types

FRAME = struct.Struct(">I")
MAX_COMPILED_BYTES = 2_000_000  # source sent to the grader for the copy check, in all
MAX_ITEMS = 5_000_000  # numbers in one answer
DENIED = {
    "subprocess.Popen": "starting a process", "os.system": "starting a process", "os.exec": "starting a process",
    "os.posix_spawn": "starting a process", "os.spawn": "starting a process", "os.fork": "starting a process",
    "os.forkpty": "starting a process", "pty.spawn": "starting a process",
    "gc.get_objects": "the garbage collector's object lists", "gc.get_referrers": "the garbage collector's object lists",
    "gc.get_referents": "the garbage collector's object lists",
    "code.__new__": "building code objects by hand", "function.__new__": "building functions from code objects",
    "sys.remote_exec": "attaching to processes",
}


# --- the channel ------------------------------------------------------------------------------------

def read_exact(fd, size):
    chunks = []
    while size:
        chunk = os.read(fd, min(size, 1 << 20))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


def make_sender(fd):
    """A function that writes one JSON frame to ``fd``, whole, whatever thread calls it."""
    lock = threading.Lock()

    def send(message):
        data = json.dumps(message, allow_nan=True).encode()
        with lock:
            os.write(fd, FRAME.pack(len(data)))
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
    return send


def receive(fd):
    (size,) = FRAME.unpack(read_exact(fd, FRAME.size))
    return read_exact(fd, size)


# --- answers as plain data ----------------------------------------------------------------------------

def encode(value, budget=None, depth=0):
    """A value as JSON data: numbers, text, lists, NumPy arrays and a few tagged kinds; anything else
    is named by its type only (the grader then says it is not what was asked)."""
    budget = budget if budget is not None else [MAX_ITEMS]
    budget[0] -= 1
    if budget[0] < 0 or depth > 40:
        raise ValueError("the answer is too large or too deeply nested to hand to the check")
    np = sys.modules.get("numpy")
    if value is None or isinstance(value, (bool, str)):
        return value if not isinstance(value, str) or len(value) <= 10_000 else value[:10_000]
    if isinstance(value, int):
        return value if -2**63 <= value < 2**63 else {"$int": str(value)[:100]}
    if isinstance(value, float):
        return value
    if isinstance(value, complex):
        return {"$complex": [value.real, value.imag]}
    if np is not None and isinstance(value, np.ndarray) and not isinstance(value, np.ma.MaskedArray):
        return encode_array(np, value, budget, depth)
    if np is not None and isinstance(value, np.generic):
        return {"$scalar": value.dtype.str, "value": encode(value.item(), budget, depth + 1)}
    if isinstance(value, list):
        return [encode(item, budget, depth + 1) for item in value]
    if isinstance(value, tuple):
        return {"$tuple": [encode(item, budget, depth + 1) for item in value]}
    if isinstance(value, range):
        return {"$range": [value.start, value.stop, value.step]} if len(value) <= MAX_ITEMS else None
    if isinstance(value, dict):
        return {"$dict": [[encode(k, budget, depth + 1), encode(v, budget, depth + 1)] for k, v in value.items()]}
    kind = type(value)
    if kind.__module__ == "irb140.tasks" and kind.__name__ == "TaskResult":
        return encode_task_result(value)
    return {"$other": f"{kind.__module__}.{kind.__qualname__}"[:200]}


def encode_array(np, array, budget, depth):
    budget[0] -= array.size
    if budget[0] < 0:
        raise ValueError("the answer is too large to hand to the check")
    if array.dtype.kind in "biuf":
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("=")).ravel().tolist()
        return {"$nd": array.dtype.newbyteorder("=").str, "shape": list(array.shape), "data": data}
    if array.dtype.kind == "c":
        flat = np.ascontiguousarray(array).ravel()
        return {"$nd": array.dtype.newbyteorder("=").str, "shape": list(array.shape),
                "data": [[float(x.real), float(x.imag)] for x in flat]}
    items = [encode(x, budget, depth + 1) for x in array.ravel().tolist()]
    return {"$nd": "O", "shape": list(array.shape), "data": items}


def encode_task_result(result):
    """A canonical TaskResult as its task and plain polynomial terms (what it pickles as)."""
    if result.simplify != "canonical" or result.parameters:
        return {"$other": "irb140.tasks.TaskResult (not a canonical result of a numeric robot)"}
    _, (task, terms, seconds, dof, _parameters, prismatic) = result.__reduce__()
    return {"$task_result": {
        "task": [task.quantity, list(task.rows), task.column,
                 list(task.velocity_pair) if task.velocity_pair is not None else None],
        "terms": [[list(key), [[list(exponents), int(numerator), int(denominator)]
                               for exponents, numerator, denominator in value]] for key, value in terms.items()],
        "seconds": float(seconds), "dof": int(dof), "prismatic": [bool(p) for p in prismatic]}}


def describe(error):
    """An exception as plain data: its type's name and message (never a traceback of this file)."""
    walked = traceback.walk_tb(error.__traceback__)
    frames = [f for f in traceback.StackSummary.extract(walked, lookup_lines=False) if f.filename.startswith("<answer")]
    where = f" (line {frames[-1].lineno} of {frames[-1].filename[1:-1]})" if frames else ""
    return {"type": type(error).__name__[:80], "message": (str(error)[:2000] + where)}


# --- what the exercise may not use ----------------------------------------------------------------------

class Unavailable:
    """Stands for a name the lesson imports but this exercise may not use; any use says why."""

    def __init__(self, name, reason, report):
        object.__setattr__(self, "_about", (name, reason, report))

    def _refuse(self, *args, **kwargs):
        name, reason, report = object.__getattribute__(self, "_about")
        report(name)
        raise ImportError(f"{name} is not available in this graded exercise: {reason}")

    __call__ = _refuse

    def __getattr__(self, attribute):
        if attribute.startswith("__") and attribute.endswith("__"):  # introspection, not use
            raise AttributeError(attribute)
        self._refuse()

    def __repr__(self):
        return f"<{object.__getattribute__(self, '_about')[0]}: not available here>"


class Inert:
    """Stands for a lesson object that grading has no use for (a viewer): every use does nothing."""

    def __getattr__(self, name):
        return self

    def __call__(self, *args, **kwargs):
        return None

    def __repr__(self):
        return "<not shown when graded>"


# modules that call C, unmarshal or start processes where no audit event sees it (CPython's test modules
# among them; the sandbox also has their files empty)
SYSTEM_ESCAPES = ("_cffi_backend", "cffi", "_posixsubprocess", "_testcapi", "_testinternalcapi", "_testbuffer",
                  "_testclinic", "_testmultiphase", "_testimportmultiple", "_testsinglephase", "_xxtestfuzz",
                  "_ctypes_test", "xxlimited", "xxlimited_35", "_xxsubinterpreters", "_xxinterpchannels",
                  "_xxsubinterpreters", "_interpreters", "_interpchannels", "_interpqueues")


def guard_settings(setup, channel):
    """What the C guard (``guard.c``) is installed with, from the setup the grader sent."""
    reals = lambda paths: sorted({os.path.realpath(path) for path in paths})  # noqa: E731
    return {"forbidden_modules": list(setup["forbidden_modules"]), "escape_modules": list(SYSTEM_ESCAPES),
            "untouchable": reals(list(setup["forbidden_files"]) + [path for path, _ in setup["fenced_files"]]),
            "reported": reals(setup["forbidden_files"]), "allowed_roots": reals(setup["allowed_roots"]),
            "denied_events": sorted(DENIED), "generated": "<irb140 generated", "channel": channel,
            "budget": MAX_COMPILED_BYTES, "seccomp": True}


def install_guard(path, settings):
    """Load the C guard from ``path`` and install it: for good, for the whole process."""
    import importlib.machinery
    import importlib.util
    import pathlib
    loader = importlib.machinery.ExtensionFileLoader("_irb140_guard", path)
    module = importlib.util.module_from_spec(importlib.util.spec_from_file_location("_irb140_guard", path,
                                                                                    loader=loader))
    loader.exec_module(module)
    return module.install(plain_path_types=(pathlib.PosixPath, pathlib.PurePosixPath), **settings)


# one cell on each engine, the installation its last statement (the guard refuses compiling a cell's
# syntax trees, which is how an engine runs what follows)
ENGINE_GUARD = """
import importlib.machinery, importlib.util, pathlib
_loader = importlib.machinery.ExtensionFileLoader("_irb140_guard", {path!r})
_guard = importlib.util.module_from_spec(importlib.util.spec_from_file_location("_irb140_guard", {path!r}, loader=_loader))
_loader.exec_module(_guard)
_guard.install(plain_path_types=(pathlib.PosixPath, pathlib.PurePosixPath), **{settings!r})
"""


# --- preparing, before any student code ------------------------------------------------------------------

def set_limits(limits):
    """The sandbox's resource limits; CPU time's hard limit a little above its soft one (SIGXCPU can be
    caught, SIGKILL cannot)."""
    for name, value in limits.items():
        which = getattr(resource, name)
        soft, hard = resource.getrlimit(which)
        value = value if hard == resource.RLIM_INFINITY else min(value, hard)
        ceiling = value + 5 if name == "RLIMIT_CPU" else value
        resource.setrlimit(which, (value, ceiling if hard == resource.RLIM_INFINITY else min(ceiling, hard)))


def model_functions(numeric):
    """A derived model's G, M, C qd and forward dynamics as plain functions, to hand to a student's
    law (:mod:`irb140.exercises.lesson11` in class, :func:`prepare` in grading: the same code on both
    sides): fresh copies of the generated NumPy functions, whose globals hold only NumPy, and a
    forward dynamics that closes over them alone. No bound method and no object the model keeps, so
    nothing handed in leads back to the model and its other functions (the RNEA's ``tau``, the
    compiled RK4 step), through attributes or through ``gc.get_referrers``.

    Parameters
    ----------
    numeric : NumericDynamics
        The model's numeric functions, NumPy backend.

    Returns
    -------
    dict
        ``"G"``, ``"M"``, ``"Cqd"``, ``"accel"`` -> function.
    """
    import numpy
    if numeric.backend != "numpy":
        raise ValueError(f"model_functions: the NumPy backend's generated functions, got backend {numeric.backend!r}")
    from irb140.codegen import compile_source
    # fresh copies of the generated functions: the model's own sit in the dict that also holds its tau
    # (gc.get_referrers found the RNEA through them)
    G, M, Cqd = (compile_source(numeric.sources[name], name) for name in ("G", "M", "Cqd"))

    def accel(q, qd, tau):
        """qdd = M(q)^-1 (tau - C(q, qd) qd - G(q)), the model's forward dynamics of one state."""
        return numpy.linalg.solve(M(q), numpy.asarray(tau, dtype=float) - Cqd(q, qd) - G(q))
    return {"G": G, "M": M, "Cqd": Cqd, "accel": accel}


def prepare(recipes, stack):
    """The objects the exercise hands to the student's code but cannot send (a cluster's client, a
    model's functions), built here before the guard goes up. A model's are kept as the plain
    functions of :func:`model_functions` only, not the model itself."""
    prepared = {}
    for name, recipe in recipes.items():
        kind = recipe[0]
        if kind == "model":
            _, robot, attribute = recipe
            key = ("model", robot.key())
            if key not in stack:
                from irb140.cache import load_or_derive
                stack[key] = model_functions(load_or_derive(robot).numeric())
            prepared[name] = stack[key][attribute]
        elif kind == "cluster":
            _, engines = recipe
            from irb140.parallel import Cluster
            cluster = Cluster(engines=engines)
            stack.setdefault("clusters", []).append(cluster)
            prepared[name] = cluster.client
        else:
            raise ValueError(f"unknown recipe {kind!r}")
    return prepared


def run_prelude(statements, placeholders, report):
    """The lesson's import statements, each on its own: one that cannot load (it needs a module
    this exercise leaves out) binds its names to :class:`Unavailable`."""
    namespace = {}
    for statement in statements:
        try:
            exec(compile(statement, "<lesson imports>", "exec"), namespace)
        except Exception as error:  # noqa: BLE001 - each statement stands alone
            import ast
            for node in ast.parse(statement).body:
                for alias in getattr(node, "names", []):
                    bound = alias.asname or alias.name.split(".")[0]
                    namespace[bound] = Unavailable(bound, f"it needs {error}", report)
    for name in placeholders:  # the lesson's checks: graded, they run apart, so a call here does nothing
        namespace[name] = Inert()
    namespace.pop("__builtins__", None)
    return namespace


def fence_modules(forbidden_modules, forbidden_functions, prelude, report):
    """Forbidden modules already loaded (empty, as the sandbox has them) and forbidden functions of
    allowed modules replaced by :class:`Unavailable` wherever they are bound; so are the modules that
    make C calls or processes without an audit event, in every loaded module."""
    for name in list(sys.modules):
        if any(name == module or name.startswith(module + ".") for module in forbidden_modules):
            sys.modules[name] = Unavailable(name, "it is the package's own code for this exercise", report)
    for name in SYSTEM_ESCAPES:
        original = sys.modules.get(name)
        if original is None:
            continue
        stand_in = Unavailable(name, "graded code starts no process and calls no C directly", lambda _: None)
        sys.modules[name] = stand_in
        for loaded in list(sys.modules.values()):
            space = None if isinstance(loaded, Unavailable) else getattr(loaded, "__dict__", None)
            if isinstance(space, dict):
                for key, value in list(space.items()):
                    if value is original:
                        space[key] = stand_in
    for module_name, function_name in forbidden_functions:
        module = sys.modules.get(module_name)
        original = getattr(module, function_name, None) if module is not None else None
        if original is None:
            continue
        stand_in = Unavailable(f"{module_name.split('.')[-1]}.{function_name}",
                               "it is the package's own code for this exercise", report)
        for loaded in list(sys.modules.values()):
            space = None if isinstance(loaded, Unavailable) else getattr(loaded, "__dict__", None)
            if isinstance(space, dict) and str(space.get("__name__", "")).startswith("irb140"):
                for key, value in list(space.items()):
                    if value is original:
                        space[key] = stand_in
        for key, value in list(prelude.items()):
            if value is original:
                prelude[key] = stand_in


# --- serving the grader ----------------------------------------------------------------------------------

class Answers:
    """The current namespace and how to answer the grader's requests."""

    def __init__(self, prelude, prepared, send):
        self.prelude, self.prepared, self.send = prelude, prepared, send
        self.namespace = {}

    def unpickle(self, data):
        prepared = self.prepared

        class Loader(pickle.Unpickler):
            def persistent_load(self, key):
                return prepared[key]
        return Loader(io.BytesIO(data)).load()

    def run(self, request):
        module = types.ModuleType("__main__")
        sys.modules["__main__"] = module
        namespace = module.__dict__
        namespace.update(self.prelude)
        namespace.update(self.prepared)  # a cluster's client, as the lesson had it
        namespace.update({name: Inert() for name in request["inert"]})
        namespace.update(self.unpickle(request["inputs"]))
        if request["push"]:  # what the lesson pushed to the engines of its cluster
            self.prepared["client"][:].push({name: namespace[name] for name in request["push"]}, block=True)
        self.namespace = namespace
        notes, error = [], None
        for index, source in enumerate(request["cells"]):
            own = index == len(request["cells"]) - 1
            try:
                code = compile(source, f"<answer cell {index + 1}>" if not own else "<answer cell>", "exec")
                exec(code, namespace)
            except BaseException as raised:  # noqa: BLE001 - the student's code may raise anything
                if not own:
                    notes.append(describe(raised))
                else:
                    error = describe(raised)
        defined = [name for name in request["defines"] if name in namespace]
        return {"ok": True, "defined": defined, "error": error, "notes": notes,
                "callable": [name for name in defined if callable(namespace[name])]}

    def call(self, request):
        function = self.namespace.get(request["name"])
        args = self.unpickle(request["args"])
        try:
            value = function(*args)
        except BaseException as raised:  # noqa: BLE001
            return {"error": describe(raised)}
        return {"value": self.encoded(value)}

    def get(self, request):
        values = {}
        for name in request["names"]:
            values[name] = self.encoded(self.namespace[name]) if name in self.namespace else {"$missing": True}
        return {"values": values}

    def encoded(self, value):
        try:
            return encode(value)
        except (ValueError, RecursionError) as error:
            return {"$other": str(error)}


def main():
    channel_in, channel_out = os.dup(0), os.dup(1)
    quiet = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(quiet, fd)
    sys.stdin, sys.stdout, sys.stderr = open(os.devnull), open(os.devnull, "w"), open(os.devnull, "w")
    send = make_sender(channel_out)
    stack = {}
    try:
        setup = pickle.loads(receive(channel_in))
        set_limits(setup["limits"])
        reported = lambda what: send({"seen": what})  # noqa: E731
        prelude = run_prelude(setup["prelude"], setup["placeholders"], reported)
        for module in setup["preload"]:
            try:
                __import__(module)
            except Exception:  # noqa: BLE001 - an optional library that is missing stays missing
                pass
        prepared = prepare(setup["recipes"], stack)
        fence_modules(setup["forbidden_modules"], setup["forbidden_functions"], prelude, reported)
        settings = guard_settings(setup, channel_out)
        for client in (prepared[name] for name, recipe in setup["recipes"].items() if recipe[0] == "cluster"):
            # the engines run the student's functions too: the same guard there, with no channel; they
            # build the functions sent to them from code objects, which is how ipyparallel sends them
            on_engines = dict(settings, channel=-1, denied_events=sorted(set(DENIED) - {"code.__new__", "function.__new__"}))
            client[:].execute("import numpy, sympy, flint, irb140.tasks, irb140.ring", block=True)  # before the guard
            client[:].execute(ENGINE_GUARD.format(path=setup["guard"], settings=on_engines), block=True)
        install_guard(setup["guard"], settings)
        del setup, settings
        answers = Answers(prelude, prepared, send)
        send({"ready": True})
        while True:
            try:
                request = pickle.loads(receive(channel_in))
            except EOFError:
                break
            handler = getattr(answers, request["op"])
            send(handler(request))
    except EOFError:
        pass
    except BaseException as error:  # noqa: BLE001 - said to the grader, whatever it is
        try:
            send({"fatal": describe(error)})
        except OSError:
            pass
    finally:
        for cluster in stack.get("clusters", []):
            try:
                cluster.stop()
            except BaseException:  # noqa: BLE001
                pass
        os._exit(0)


if __name__ == "__main__":
    main()
