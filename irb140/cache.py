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
import math
import os
import re
import stat
import warnings
from pathlib import Path

import sympy as sp

from . import __version__
from .tasks import LEVELS
from .dynamics_model import DynamicsModel
from .derivation import derive
from .symbols import joint_symbols, model_entries
from .files import cache_dir, private_file_problem, private_folder_problem, private_mode, write_json
from .robot import Robot, robot_from_rows

FORMAT = "irb140-dynamics-model"
FORMAT_VERSION = 3  # 3: canonical terms in FLINT's generator order (s, c, rates); levels readable (sums of angles) and trigsimp


class ModelFileError(ValueError):
    """A model file that is missing, damaged, or made for another robot, level or version.

    A ``ValueError``; its message names the file and what is wrong with it, and nothing is
    loaded when it is raised.

    Examples
    --------
    >>> issubclass(ModelFileError, ValueError)
    True
    """


# --- a safe JSON form of SymPy expressions -------------------------------------------------------

_FUNCTIONS = {"cos": sp.cos, "sin": sp.sin, "atan": sp.atan}  # atan: twists 2 atan(t) of URDF frames at general angles


def expr_to_json(expr: sp.Expr):
    """A SymPy expression as nested lists (only the node types the models use).

    Parameters
    ----------
    expr : sympy.Expr
        Built of integers, rationals, symbols, sums, products, integer powers, cos and sin.

    Returns
    -------
    list
        A JSON-ready tree; :func:`expr_from_json` reads it back.

    Examples
    --------
    >>> expr_to_json(2 * sp.cos(sp.Symbol("q1")))
    ['mul', ['int', '2'], ['cos', ['sym', 'q1']]]
    """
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


# What a file may contain: names the package writes (joint symbols, the inertial-parameter and
# length names of models.symbolic_robot), integers of at most MAX_DIGITS digits, exponents that
# small, and trees at most MAX_DEPTH deep (the raw IRB 140 trees are 23 deep). Those bound each node,
# not what the nodes become together: SymPy evaluates a power of a product with a number in it
# when the code generator rebuilds the tree, and nested, each power multiplies the last one's digits
# and degree, so that (3 (3 (3 (3 (3 q)^64)^64)^64)^64)^64 is a number of 5e8 digits, computed for
# minutes. So every node's evaluated size is bounded too: its degree (in the symbols and the cos/sin
# terms) and the digits of its largest number, as SymPy would make them.
_NAME = re.compile(r"^(q|qd|qdd|m|mx|my|mz|XX|XY|XZ|YY|YZ|ZZ|a|d)([1-9][0-9]{0,2})$")
MAX_DEPTH = 200
MAX_DIGITS = 1000  # a URDF arm at general angles has coefficients of a few hundred digits
MAX_EXPONENT = 64
MAX_DEGREE = 1024  # evaluated; the package's models are of degree below 100
MAX_EVALUATED_DIGITS = 4000  # evaluated; below the 4300 digits that Python (and so the code printer) writes out
MAX_FILE_BYTES = 256 * 2**20


def _integer(value, what: str = "integer") -> int:
    if type(value) is int and value.bit_length() <= 3300:  # what json gives: below 10^994, no text to check
        return value
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise ModelFileError(f"malformed {what} {value!r}")
    text = str(value)
    digits = text[1:] if text.startswith("-") else text
    if len(digits) > MAX_DIGITS or not (digits.isascii() and digits.isdigit()):
        raise ModelFileError(f"{what} {text[:20]!r}{'...' if len(text) > 20 else ''} is not an integer of at most "
                             f"{MAX_DIGITS} digits")
    return int(text)


def expr_from_json(node, symbols: dict, depth: int = 0):
    """The SymPy expression a nested list stands for (the inverse of :func:`expr_to_json`).

    Only the node types :func:`expr_to_json` writes, the symbol names given, bounded integers and
    exponents, trees at most ``MAX_DEPTH`` deep and of bounded size once evaluated (degree at most
    ``MAX_DEGREE``, numbers of at most ``MAX_EVALUATED_DIGITS`` digits: nested powers multiply
    them) are accepted: the file is untrusted, and no text ever reaches ``sympify``.

    Parameters
    ----------
    node : list
        The JSON form.
    symbols : dict
        Name -> SymPy symbol, the only names allowed.
    depth : int
        The depth of ``node`` in the whole tree (for the bound; callers leave it 0).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ModelFileError
        For any node, name or number outside what is accepted.

    Examples
    --------
    >>> q1 = sp.Symbol("q1")
    >>> expr_from_json(["mul", ["int", "2"], ["cos", ["sym", "q1"]]], {"q1": q1})
    2*cos(q1)
    >>> power = ["pow", ["mul", ["int", "3"], ["sym", "q1"]], ["int", "64"]]
    >>> expr_from_json(["pow", ["mul", ["int", "3"], power], ["int", "64"]], {"q1": q1})
    Traceback (most recent call last):
    ...
    irb140.cache.ModelFileError: expression of degree 4096 once evaluated (nested powers), more than 1024
    """
    return _read_node(node, symbols, depth)[0]


def _number_digits(number: sp.Rational) -> float:
    """Decimal digits of a rational's larger part (log10, from the bit length: no text conversion)."""
    return max(abs(number.p).bit_length(), number.q.bit_length()) * 0.30103


def _assembled(operation, args: list) -> sp.Expr:
    """``operation`` of ``args`` as written: one argument is itself (as ``evaluate=False`` gives)."""
    if not args:
        return operation.identity
    return args[0] if len(args) == 1 else operation._from_args(args)


def _read_node(node, symbols: dict, depth: int) -> tuple[sp.Expr, int, float]:
    """:func:`expr_from_json`'s work: the expression, with bounds on its degree and its numbers' digits
    once SymPy evaluates it (a sum: the largest of its terms'; a product: their sum; a power: its base's
    times the exponent's numerator), refused past ``MAX_DEGREE`` or ``MAX_EVALUATED_DIGITS``."""
    if depth > MAX_DEPTH:
        raise ModelFileError(f"expression nested deeper than {MAX_DEPTH} levels")
    if not isinstance(node, list) or not node or not isinstance(node[0], str):
        raise ModelFileError(f"malformed expression node {str(node)[:80]}")
    head, args = node[0], node[1:]
    arity = {"int": 1, "rat": 2, "pi": 0, "sym": 1, "pow": 2, "add": None, "mul": None,
             **{name: 1 for name in _FUNCTIONS}}
    if head not in arity:
        raise ModelFileError(f"unknown expression node type {head[:40]!r}")
    if arity[head] is not None and len(args) != arity[head]:
        raise ModelFileError(f"expression node {head!r} with {len(args)} arguments (expected {arity[head]})")
    if head == "int":
        number = sp.Integer(_integer(args[0]))
        return number, 0, _number_digits(number)
    if head == "rat":
        numerator, denominator = _integer(args[0], "numerator"), _integer(args[1], "denominator")
        if denominator == 0:
            raise ModelFileError("a rational with denominator 0")
        number = sp.Rational(numerator, denominator)
        return number, 0, _number_digits(number)
    if head == "pi":
        return sp.pi, 0, 0.0
    if head == "sym":
        name = args[0]
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelFileError(f"symbol name {str(name)[:60]!r} is not one the package writes")
        if name not in symbols:
            symbols[name] = sp.Symbol(name, real=True)
        return symbols[name], 1, 0.0
    read = [_read_node(a, symbols, depth + 1) for a in args]
    inner, degrees, digits = [r[0] for r in read], [r[1] for r in read], [r[2] for r in read]
    # sums and products as they were written (from evaluated trees), without SymPy's flattening pass
    if head == "add":
        expr, degree, size = _assembled(sp.Add, inner), max(degrees), max(digits) + math.log10(len(inner))
    elif head == "mul":
        expr, degree, size = _assembled(sp.Mul, inner), sum(degrees), sum(digits)
    elif head == "pow":
        exponent = inner[1]
        if not (exponent.is_Rational and abs(exponent.p) <= MAX_EXPONENT and exponent.q <= MAX_EXPONENT):
            raise ModelFileError(f"exponent {str(exponent)[:20]} is not a rational of at most {MAX_EXPONENT}")
        expr, degree, size = (sp.Pow(inner[0], exponent, evaluate=False), degrees[0] * abs(exponent.p),
                              digits[0] * abs(exponent.p))
    else:  # cos, sin, atan: a term of degree 1, whatever its argument evaluates to
        # not evaluated again: the file was written from an evaluated tree (SymPy's evaluation of the
        # argument, looking for multiples of pi, was most of the time to load a readable 7-joint model)
        expr, degree, size = _FUNCTIONS[head](inner[0], evaluate=False), max(1, degrees[0]), digits[0]
    if degree > MAX_DEGREE:
        raise ModelFileError(f"expression of degree {degree} once evaluated (nested powers), more than {MAX_DEGREE}")
    if size > MAX_EVALUATED_DIGITS:
        raise ModelFileError(f"expression with a number of about {size:.0f} digits once evaluated (nested powers), more "
                             f"than {MAX_EVALUATED_DIGITS}")
    return expr, degree, size


def terms_from_json(value, generators: int) -> list[tuple[tuple[int, ...], int, int]]:
    """Canonical-form terms (exponents, numerator, denominator) read from untrusted JSON data, checked
    before they reach a ring.

    Parameters
    ----------
    value : object
        What ``json.loads`` gave: a list of ``[exponents, numerator, denominator]``.
    generators : int
        How many exponents each term must have (the ring's generators).

    Returns
    -------
    list of (tuple of int, int, int)

    Raises
    ------
    ModelFileError
        For anything else.

    Examples
    --------
    >>> terms_from_json([[[1, 0], 3, 2]], 2)
    [((1, 0), 3, 2)]
    """
    if not isinstance(value, list):
        raise ModelFileError("canonical entry is not a list of terms")
    terms = []
    for term in value:
        if not (isinstance(term, list) and len(term) == 3 and isinstance(term[0], list) and len(term[0]) == generators):
            raise ModelFileError(f"malformed canonical term {str(term)[:80]}")
        exponents = tuple(term[0])
        if all(type(e) is int and 0 <= e <= MAX_EXPONENT for e in exponents):  # each one a plain int in range
            terms.append((exponents, _integer(term[1], "numerator"), _positive(term[2])))
            continue
        exponents = tuple(_integer(e, "exponent") for e in exponents)
        if any(not 0 <= e <= MAX_EXPONENT for e in exponents):
            raise ModelFileError(f"canonical term exponents {exponents} outside 0..{MAX_EXPONENT}")
        terms.append((exponents, _integer(term[1], "numerator"), _positive(term[2])))
    return terms


def _positive(value) -> int:
    denominator = _integer(value, "denominator")
    if denominator <= 0:
        raise ModelFileError(f"canonical term with denominator {denominator}")
    return denominator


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
                **({"prismatic": True} if link.prismatic else {}),  # revolute links are stored as they always were
            }
            for link in robot.links
        ],
    }


def _robot_from_json(data: dict) -> Robot:
    """The stored robot, validated as :func:`irb140.robot.robot_from_rows` validates one; it must
    be numeric (models of symbolic robots are never stored)."""
    symbols: dict = {}
    value = lambda node: expr_from_json(node, symbols)  # noqa: E731
    links = data["links"]
    if not isinstance(links, list) or not isinstance(data["name"], str):
        raise ModelFileError("malformed robot description")
    if any(not isinstance(link, dict) or type(link.get("prismatic", False)) is not bool for link in links):
        raise ModelFileError("malformed robot description: a link's 'prismatic' must be true or false")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # lumped (physical=False) robots are stored too; the key decides
        robot = robot_from_rows(
            data["name"], [[value(v) for v in link["dh"]] for link in links], [value(link["mass"]) for link in links],
            [[value(v) for v in link["com"]] for link in links],
            [[[value(v) for v in row] for row in link["inertia"]] for link in links],
            gravity=[value(g) for g in data["gravity"]], convention=data["convention"], physical=False,
            joint_types=["prismatic" if link.get("prismatic", False) else "revolute" for link in links])
    if symbols:
        raise ModelFileError(f"the stored robot has symbols {sorted(symbols)}; stored robots are numeric")
    return robot


def model_key(robot: Robot, simplify: str) -> str:
    """What a stored model must match: the robot's parameters, the level and the package version.

    Parameters
    ----------
    robot : Robot
        The robot.
    simplify : str
        The simplification level.

    Returns
    -------
    str
        A SHA-256 hex digest; any change of parameter, level or version changes it.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> model_key(planar_2link(), "canonical") == model_key(planar_2link(), "readable")
    False
    """
    text = repr((robot.key(), simplify, __version__, FORMAT_VERSION))
    return hashlib.sha256(text.encode()).hexdigest()


def _checksum(content: dict) -> str:
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


# --- files ------------------------------------------------------------------------------------------

def save_model(model: DynamicsModel, path: str | os.PathLike, mode: int | None = None) -> Path:
    """Write ``model`` to ``path`` atomically (a temporary file, then a rename): a reader never
    sees a half-written file, and a failed write leaves the old file as it was.

    Parameters
    ----------
    model : DynamicsModel
    path : path-like
        Where to write (its folder must exist).
    mode : int, optional
        File permissions, as for :func:`irb140.files.atomic_open` (the cache writes files only
        their owner may change).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    See :func:`load_model`.
    """
    if model.robot.is_symbolic:
        raise ValueError("save_model: models with symbolic parameters are not stored; derive them afresh")
    n = model.dof
    if model.simplify == "canonical":
        trig, M, Cqd, G = model.canonical_ring()  # the stored polynomials, when the model has them
        encode = trig.to_terms
    else:
        M, Cqd, G, encode = model.M.tolist(), list(model.Cqd), list(model.G), expr_to_json
    content = {
        "robot": _robot_to_json(model.robot),
        "simplify": model.simplify,
        "method": model.method,
        "M": [[encode(M[i][j]) for j in range(i + 1)] for i in range(n)],
        "Cqd": [encode(x) for x in Cqd],
        "G": [encode(x) for x in G],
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
    return write_json(path, document, indent=None, mode=mode)


def load_model(path: str | os.PathLike, robot: Robot | None = None, simplify: str | None = None) -> DynamicsModel:
    """Read a model written by :func:`save_model`.

    Parameters
    ----------
    path : path-like
        The model file.
    robot : Robot, optional
        The robot the file must be of.
    simplify : str, optional
        The level the file must be at.

    Returns
    -------
    DynamicsModel

    Raises
    ------
    ModelFileError
        When the file is unreadable, damaged (checksum), from another package version, or (when
        ``robot``/``simplify`` are given) for another robot or level.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = save_model(derive(planar_2link()), pathlib.Path(folder) / "arm.json")
    ...     load_model(path, planar_2link()).M[1, 1]
    7/20
    """
    path = Path(path)
    try:
        document = json.loads(_read_regular_file(path))
    except (ValueError, RecursionError) as error:  # not JSON, an integer past Python's limit, too deep
        raise ModelFileError(f"{path}: not a readable model file ({str(error)[:200]})") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an irb140 model file")
    version = document.get("format_version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise ModelFileError(f"{path}: format version {str(version)[:20]!r} is not a whole number (this package "
                             f"reads version {FORMAT_VERSION}); derive it again")
    if version != FORMAT_VERSION:
        raise ModelFileError(f"{path}: format version {version}, this package reads {FORMAT_VERSION}; derive it again")
    content = document.get("content")
    if not isinstance(content, dict) or document.get("checksum") != _checksum(content):
        raise ModelFileError(f"{path}: damaged (checksum mismatch)")
    try:
        stored_robot = _robot_from_json(content["robot"])
        level = content["simplify"]
    except (KeyError, TypeError, ValueError, ZeroDivisionError, RecursionError) as error:
        raise ModelFileError(f"{path}: damaged robot description ({str(error)[:300]})") from None
    if document.get("key") != model_key(stored_robot, level):
        raise ModelFileError(
            f"{path}: written by irb140 {document.get('package_version')} (this is {__version__}); derive it again")
    if robot is not None and robot.key() != stored_robot.key():
        raise ModelFileError(f"{path}: holds a model of another robot ({stored_robot.name!r})")
    if simplify is not None and simplify != level:
        raise ModelFileError(f"{path}: holds the {level!r} level, not {simplify!r}")
    try:
        return _model_from_content(stored_robot if robot is None else robot, content)
    except (KeyError, IndexError, TypeError, ValueError, ZeroDivisionError, RecursionError) as error:
        raise ModelFileError(f"{path}: damaged expressions ({str(error)[:300]})") from None


def _read_regular_file(path: Path) -> str:
    """The text of ``path`` if it is a regular file of at most ``MAX_FILE_BYTES``; a directory, FIFO,
    device or socket is refused without being read (opening a FIFO for reading would block)."""
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise ModelFileError(f"{path}: no such model file") from None
    except OSError as error:
        raise ModelFileError(f"{path}: cannot be opened ({error.strerror})") from None
    status = os.fstat(descriptor)
    if not stat.S_ISREG(status.st_mode):
        os.close(descriptor)
        raise ModelFileError(f"{path}: not a regular file; remove it (the cache writes files only)")
    if status.st_size > MAX_FILE_BYTES:
        os.close(descriptor)
        raise ModelFileError(f"{path}: {status.st_size} bytes, more than a model file can hold")
    with os.fdopen(descriptor, "rb") as stream:
        try:
            return stream.read(MAX_FILE_BYTES + 1).decode()
        except (OSError, UnicodeDecodeError) as error:
            raise ModelFileError(f"{path}: not a readable model file ({error})") from None


def _model_from_content(robot: Robot, content: dict) -> DynamicsModel:
    n = robot.dof
    q, qd, qdd = joint_symbols(n)
    level = content["simplify"]
    symbols = {s.name: s for s in (*q, *qd, *qdd)}
    if level not in LEVELS:
        raise ValueError(f"unknown level {str(level)[:20]!r}")
    method, timings, sizes = (str(content.get("method", "sequential")), dict(content.get("timings", {})),
                              dict(content.get("sizes", {})))
    if not (len(content["M"]) == n and all(len(row) == i + 1 for i, row in enumerate(content["M"]))
            and len(content["Cqd"]) == n and len(content["G"]) == n):
        raise ValueError("wrong number of entries")
    if level == "canonical":  # checked terms; the SymPy matrices are built when first used
        trig = robot.ring()

        def read(value, quantity):
            terms = terms_from_json(value, trig.generators)
            _check_canonical_terms(terms, n, quantity)
            return trig.from_terms(terms)

        polynomials = {key: read(content[key[0]][key[1]][key[2]] if key[0] == "M" else content[key[0]][key[1]], key[0])
                       for key in model_entries(n)}
        return DynamicsModel(robot, level, q, qd, qdd, method=method, timings=timings, sizes=sizes,
                             polynomials=polynomials)

    def decode(value, quantity):
        expr = expr_from_json(value, symbols)
        allowed = set(q) | (set(qd) if quantity == "Cqd" else set())
        unknown = expr.free_symbols - allowed
        if unknown:
            raise ModelFileError(f"a {quantity} entry in symbols {sorted(map(str, unknown))}; {quantity} depends "
                                 f"only on {DEPENDS_ON[quantity]} of this robot's joints")
        return expr

    M = sp.zeros(n, n)
    for i in range(n):
        for j in range(i + 1):
            M[i, j] = M[j, i] = decode(content["M"][i][j], "M")
    return DynamicsModel(robot, level, q, qd, qdd, M, sp.Matrix([decode(x, "Cqd") for x in content["Cqd"]]),
                         sp.Matrix([decode(x, "G") for x in content["G"]]), method, timings, sizes)


DEPENDS_ON = {"M": "q", "G": "q", "Cqd": "q and qd (quadratic in qd)"}


def _check_canonical_terms(terms, n: int, quantity: str):
    """What each stored quantity may contain (generators s, c, qd, qdd): every s_i to at most the
    first power (the canonical form), no qdd anywhere, no qd in M and G, and exactly degree 2 in
    qd in C qd. A file that breaks this is not a model of any robot."""
    for exponents, _, _ in terms:
        if any(e > 1 for e in exponents[:n]):
            raise ModelFileError(f"a {quantity} term {exponents} has sin q_i to a power above 1; not canonical")
        rate_degree = sum(exponents[2 * n:3 * n])
        if any(exponents[3 * n:4 * n]) or rate_degree != (2 if quantity == "Cqd" else 0):
            raise ModelFileError(f"a {quantity} term {exponents} is of degree {rate_degree} in qd "
                                 f"{'with qdd ' if any(exponents[3 * n:4 * n]) else ''}; {quantity} depends only on "
                                 f"{DEPENDS_ON[quantity]}")


def cache_path(robot: Robot, simplify: str, directory: str | os.PathLike | None = None) -> Path:
    """The cache file for a robot and a simplification level.

    Parameters
    ----------
    robot : Robot
        The robot the model is for.
    simplify : str
        The level (``"canonical"``, ``"readable"``, ...).
    directory : path, optional
        The cache folder (default :func:`irb140.files.cache_dir`).

    Returns
    -------
    pathlib.Path
        ``model-<first 20 hex digits of model_key>-<level>.json`` in that folder.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> cache_path(planar_2link(), "canonical", "/tmp").name.endswith("-canonical.json")
    True
    """
    return Path(directory or cache_dir()) / f"model-{model_key(robot, simplify)[:20]}-{simplify}.json"


def load_or_derive(robot: Robot, simplify: str = "canonical", directory: str | os.PathLike | None = None,
                   **derive_options) -> DynamicsModel:
    """The derived model of ``robot`` from the cache, or derived now (sequentially) and cached.

    A damaged, mismatched or unreadable cache file is reported with a warning, never trusted, and
    replaced. The cache is trusted only as the compiled cache is: the folder must be ours and
    writable by nobody else, and so must each file (whoever can write there could change the
    model every lesson computes with); otherwise the model is derived and returned uncached, with a
    warning. Where the cache cannot be written (a read-only folder, say) the model is likewise
    returned uncached. Models of symbolic robots are derived and returned, never cached.

    Parameters
    ----------
    robot : Robot
    simplify : str
        The level, as for :func:`irb140.derivation.derive`.
    directory : path-like, optional
        The cache folder (default: the user's cache, ``irb140.files.cache_dir()``).
    **derive_options
        Passed to :func:`irb140.derivation.derive` when the model is derived.

    Returns
    -------
    DynamicsModel

    Examples
    --------
    >>> import tempfile
    >>> from irb140.arms import planar_2link
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     first = load_or_derive(planar_2link(), directory=folder)   # derived and cached
    ...     again = load_or_derive(planar_2link(), directory=folder)   # read back
    >>> again.M == first.M
    True
    """
    if robot.is_symbolic:
        return derive(robot, simplify=simplify, **derive_options)
    folder = Path(directory or cache_dir())
    problem = private_folder_problem(folder)
    if problem is not None:
        warnings.warn(f"not using the model cache: {problem}; deriving the model and returning it uncached",
                      stacklevel=2)
        return derive(robot, simplify=simplify, **derive_options)
    path = cache_path(robot, simplify, folder)
    if os.path.lexists(path):
        try:
            untrusted = private_file_problem(path)
            if untrusted is not None and stat.S_ISREG(os.lstat(path).st_mode):
                raise ModelFileError(f"{untrusted}, so anybody could have written it")
            return load_model(path, robot=robot, simplify=simplify)
        except ModelFileError as error:
            warnings.warn(f"ignoring the cached model: {error}; deriving it again", stacklevel=2)
    model = derive(robot, simplify=simplify, **derive_options)
    try:
        save_model(model, path, mode=private_mode())
    except OSError as error:
        warnings.warn(f"could not cache the model at {path} ({error.strerror or error}); returning it uncached",
                      stacklevel=2)
    return model


__all__ = [
    "ModelFileError", "cache_dir", "cache_path", "expr_from_json", "expr_to_json", "load_model",
    "load_or_derive", "model_key", "save_model", "terms_from_json",
]
