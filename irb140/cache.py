"""Saving and loading derived models: plain JSON, written atomically, checked on the way back in.

A model file holds the robot, the simplification level and the expressions: canonical
polynomials as (exponents, numerator, denominator) terms, other levels as a small JSON tree of
SymPy nodes (``Add``, ``Mul``, ``Pow``, ``cos``, ``sin``, symbols, rationals, pi). Nothing is
``eval``-ed or unpickled when a file is read, so a file from elsewhere can do no more than fail
to load. A checksum over the content and a key over (robot parameters, level, package version)
catch damaged and stale files; :func:`load_or_derive` then derives afresh and rewrites the file.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

import sympy as sp

from . import __version__
from .derive import DynamicsModel, TrigRing, derive, joint_symbols
from .files import write_json
from .models import Link, Robot

FORMAT = "irb140-dynamics-model"
FORMAT_VERSION = 1


class ModelFileError(ValueError):
    """A model file that is missing, damaged, or made for another robot, level or version."""


# --- a safe JSON form of SymPy expressions -------------------------------------------------------

_FUNCTIONS = {"cos": sp.cos, "sin": sp.sin}


def expr_to_json(expr: sp.Expr):
    """A SymPy expression as nested lists (only the node types the models use)."""
    expr = sp.sympify(expr)
    if expr.is_Integer:
        return ["int", str(expr)]
    if expr.is_Rational:
        return ["rat", str(expr.p), str(expr.q)]
    if expr is sp.pi:
        return ["pi"]
    if expr.is_Symbol:
        return ["sym", expr.name]
    if expr.is_Add:
        return ["add", *[expr_to_json(a) for a in expr.args]]
    if expr.is_Mul:
        return ["mul", *[expr_to_json(a) for a in expr.args]]
    if expr.is_Pow:
        return ["pow", expr_to_json(expr.base), expr_to_json(expr.exp)]
    if expr.func.__name__ in _FUNCTIONS:
        return [expr.func.__name__, expr_to_json(expr.args[0])]
    raise ValueError(f"cannot store {type(expr).__name__} nodes ({expr}) in a model file")


def expr_from_json(node, symbols: dict):
    """Inverse of :func:`expr_to_json`; ``symbols`` maps names to the SymPy symbols to use."""
    if not isinstance(node, list) or not node or not isinstance(node[0], str):
        raise ModelFileError(f"malformed expression node {node!r}")
    head, args = node[0], node[1:]
    try:
        if head == "int":
            return sp.Integer(int(args[0]))
        if head == "rat":
            return sp.Rational(int(args[0]), int(args[1]))
        if head == "pi":
            return sp.pi
        if head == "sym":
            name = str(args[0])
            return symbols.setdefault(name, sp.Symbol(name, real=True))
        if head == "add":
            return sp.Add(*[expr_from_json(a, symbols) for a in args], evaluate=False)
        if head == "mul":
            return sp.Mul(*[expr_from_json(a, symbols) for a in args], evaluate=False)
        if head == "pow":
            return sp.Pow(expr_from_json(args[0], symbols), expr_from_json(args[1], symbols), evaluate=False)
        if head in _FUNCTIONS:
            return _FUNCTIONS[head](expr_from_json(args[0], symbols))
    except (IndexError, TypeError, ValueError) as error:
        raise ModelFileError(f"malformed expression node {node!r}: {error}") from None
    raise ModelFileError(f"unknown expression node type {head!r}")


def _robot_to_json(robot: Robot) -> dict:
    return {
        "name": robot.name,
        "convention": robot.convention,
        "gravity": [expr_to_json(g) for g in robot.gravity],
        "links": [
            {
                "dh": [expr_to_json(v) for v in (link.a, link.d, link.alpha, link.theta_offset)],
                "mass": expr_to_json(link.mass),
                "com": [expr_to_json(v) for v in link.com],
                "inertia": [[expr_to_json(v) for v in row] for row in link.inertia],
            }
            for link in robot.links
        ],
    }


def _robot_from_json(data: dict) -> Robot:
    symbols: dict = {}
    value = lambda node: expr_from_json(node, symbols)  # noqa: E731
    links = tuple(
        Link(*(value(v) for v in link["dh"]), mass=value(link["mass"]),
             com=tuple(value(v) for v in link["com"]),
             inertia=tuple(tuple(value(v) for v in row) for row in link["inertia"]))
        for link in data["links"]
    )
    return Robot(name=data["name"], links=links, gravity=tuple(value(g) for g in data["gravity"]),
                 convention=data["convention"])


def model_key(robot: Robot, simplify: str) -> str:
    """What a stored model must match: the robot's parameters, the level and the package version."""
    text = repr((robot.key(), simplify, __version__, FORMAT_VERSION))
    return hashlib.sha256(text.encode()).hexdigest()


def _checksum(content: dict) -> str:
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


# --- files ------------------------------------------------------------------------------------------

def save_model(model: DynamicsModel, path: str | os.PathLike) -> Path:
    """Write ``model`` to ``path`` atomically (a temporary file, then a rename): a reader never
    sees a half-written file, and a failed write leaves the old file as it was."""
    if model.robot.is_symbolic:
        raise ValueError("save_model: models with symbolic parameters are not stored; derive them afresh")
    n = model.dof
    trig = TrigRing(n) if model.simplify == "canonical" else None

    def encode(expr):
        if trig is not None:
            return trig.to_terms(trig.from_expr(expr, model.q, model.qd, model.qdd))
        return expr_to_json(expr)

    content = {
        "robot": _robot_to_json(model.robot),
        "simplify": model.simplify,
        "method": model.method,
        "M": [[encode(model.M[i, j]) for j in range(i + 1)] for i in range(n)],
        "Cqd": [encode(x) for x in model.Cqd],
        "G": [encode(x) for x in model.G],
        "timings": model.timings,
        "sizes": model.sizes,
    }
    document = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "package_version": __version__,
        "key": model_key(model.robot, model.simplify),
        "checksum": _checksum(content),
        "content": content,
    }
    return write_json(path, document, indent=None)


def load_model(path: str | os.PathLike, robot: Robot | None = None, simplify: str | None = None) -> DynamicsModel:
    """Read a model written by :func:`save_model`.

    Raises :class:`ModelFileError` when the file is unreadable, damaged (checksum), from another
    package version, or (when ``robot``/``simplify`` are given) for another robot or level.
    """
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelFileError(f"{path}: no such model file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ModelFileError(f"{path}: not a readable model file ({error})") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an irb140 model file")
    content = document.get("content")
    if not isinstance(content, dict) or document.get("checksum") != _checksum(content):
        raise ModelFileError(f"{path}: damaged (checksum mismatch)")
    try:
        stored_robot = _robot_from_json(content["robot"])
        level = content["simplify"]
    except (KeyError, TypeError, ValueError) as error:
        raise ModelFileError(f"{path}: damaged robot description ({error})") from None
    if document.get("key") != model_key(stored_robot, level):
        raise ModelFileError(
            f"{path}: written by irb140 {document.get('package_version')} (this is {__version__}); derive it again")
    if robot is not None and robot.key() != stored_robot.key():
        raise ModelFileError(f"{path}: holds a model of another robot ({stored_robot.name!r})")
    if simplify is not None and simplify != level:
        raise ModelFileError(f"{path}: holds the {level!r} level, not {simplify!r}")
    try:
        return _model_from_content(stored_robot if robot is None else robot, content)
    except (KeyError, IndexError, TypeError, ValueError) as error:
        raise ModelFileError(f"{path}: damaged expressions ({error})") from None


def _model_from_content(robot: Robot, content: dict) -> DynamicsModel:
    n = robot.dof
    q, qd, qdd = joint_symbols(n)
    level = content["simplify"]
    symbols = {s.name: s for s in (*q, *qd, *qdd)}
    trig = TrigRing(n) if level == "canonical" else None

    def decode(value):
        if trig is not None:
            return trig.to_expr(trig.from_terms(value), q, qd, qdd)
        return expr_from_json(value, symbols)

    M = sp.zeros(n, n)
    for i in range(n):
        for j in range(i + 1):
            M[i, j] = M[j, i] = decode(content["M"][i][j])
    Cqd = sp.Matrix([decode(x) for x in content["Cqd"]])
    G = sp.Matrix([decode(x) for x in content["G"]])
    if Cqd.shape != (n, 1) or G.shape != (n, 1):
        raise ValueError("wrong number of entries")
    return DynamicsModel(robot, level, q, qd, qdd, M, Cqd, G, content.get("method", "sequential"),
                         dict(content.get("timings", {})), dict(content.get("sizes", {})))


def cache_dir() -> Path:
    """Where derived models are kept: ``$IRB140_CACHE_DIR``, else ``$XDG_CACHE_HOME/irb140``,
    else ``~/.cache/irb140``."""
    if os.environ.get("IRB140_CACHE_DIR"):
        return Path(os.environ["IRB140_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "irb140"


def cache_path(robot: Robot, simplify: str, directory: str | os.PathLike | None = None) -> Path:
    """The cache file for this robot and level."""
    return Path(directory or cache_dir()) / f"model-{model_key(robot, simplify)[:20]}-{simplify}.json"


def load_or_derive(robot: Robot, simplify: str = "canonical", directory: str | os.PathLike | None = None,
                   **derive_options) -> DynamicsModel:
    """The derived model of ``robot`` from the cache, or derived now (sequentially) and cached.

    A damaged or mismatched cache file is reported with a warning, never trusted, and replaced.
    """
    path = cache_path(robot, simplify, directory)
    if path.exists():
        try:
            return load_model(path, robot=robot, simplify=simplify)
        except ModelFileError as error:
            warnings.warn(f"ignoring the cached model: {error}; deriving it again", stacklevel=2)
    model = derive(robot, simplify=simplify, **derive_options)
    save_model(model, path)
    return model


__all__ = [
    "ModelFileError", "cache_dir", "cache_path", "expr_from_json", "expr_to_json", "load_model",
    "load_or_derive", "model_key", "save_model",
]
