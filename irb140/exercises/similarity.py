"""Is a student's function (nearly) a copy of the package's own, or of the published solution?

The sandbox leaves out the package's code for what an exercise asks, so a graded answer cannot
call it; what it can do is carry a copy: pasted into the cell, or ``exec``-ed from a string (the
sandbox sends the grader every piece of source compiled at run time). This module compares each
function a student defines with each function of the code being written, on their syntax trees
with docstrings dropped and the local names renamed in order of appearance, so that renaming
variables or reformatting changes nothing. Short functions are not compared: a two-line answer
is the same as anyone's.
"""

from __future__ import annotations

import ast
import collections
import copy
import difflib
import functools
import sys
from dataclasses import dataclass
from pathlib import Path

MINIMUM_TOKENS = 150  # below this (a formula, a short loop) any right answer looks like any other
MAXIMUM_TOKENS = 6000  # what is compared of one function (the package's longest has fewer)
COPY = 0.9  # the share of the normalised tree that makes a function a copy


@dataclass(frozen=True)
class Likeness:
    """How much of one student function matches a reference function.

    Parameters
    ----------
    function : str
        The student's function.
    reference : str
        ``module.function`` of the package, or the solution's name.
    ratio : float
        The matching share of their normalised trees, 0 to 1.

    Examples
    --------
    >>> print(Likeness("my_rnea", "rnea.rnea", 0.97))
    my_rnea is 97 % the same syntax tree as rnea.rnea
    """

    function: str
    reference: str
    ratio: float

    def __str__(self) -> str:
        return f"{self.function} is {self.ratio:.0%} the same syntax tree as {self.reference}".replace("%", " %")


class _DeadCode(ast.NodeTransformer):
    """Drops what never runs or does nothing (``if False:`` bodies, bare constants), so that padding
    a copy with dead code does not hide it."""

    def visit_If(self, node):
        self.generic_visit(node)
        if isinstance(node.test, ast.Constant):
            kept = node.body if node.test.value else node.orelse
            return kept or None
        return node

    visit_While = visit_If

    def visit_Expr(self, node):
        return None if isinstance(node.value, ast.Constant) else self.generic_visit(node)


class _Normaliser(ast.NodeVisitor):
    """The preorder tokens of a function: node types, attribute and global names, constants; its own
    arguments and local variables as v0, v1, ... in order of appearance."""

    def __init__(self, local_names: set[str]):
        self.local_names, self.renamed, self.tokens = local_names, {}, []

    def name(self, identifier: str) -> str:
        if identifier not in self.local_names:
            return identifier
        return self.renamed.setdefault(identifier, f"v{len(self.renamed)}")

    def generic_visit(self, node):
        self.tokens.append(type(node).__name__)
        if isinstance(node, ast.Name):
            self.tokens.append(self.name(node.id))
        elif isinstance(node, ast.arg):
            self.tokens.append(self.name(node.arg))
        elif isinstance(node, ast.Attribute):
            self.tokens.append(node.attr)
        elif isinstance(node, ast.Constant):
            self.tokens.append(repr(node.value)[:40])
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            self.tokens.append("def")
        super().generic_visit(node)


def _without_docstring(body: list) -> list:
    first = body[0] if body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        return body[1:]
    return body


def _local_names(function: ast.AST) -> set[str]:
    names = {a.arg for a in ast.walk(function.args) if isinstance(a, ast.arg)}
    names |= {node.id for node in ast.walk(function) if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)}
    return names


def tokens(function: ast.FunctionDef) -> list[str]:
    """The normalised tokens of a function definition (see the module docstring).

    Parameters
    ----------
    function : ast.FunctionDef
        The definition.

    Returns
    -------
    list of str

    Examples
    --------
    >>> one = ast.parse("def f(x):\\n    y = x + 1\\n    return y").body[0]
    >>> two = ast.parse("def g(a):\\n    '''Doc.'''\\n    b = a + 1\\n    return b").body[0]
    >>> tokens(one) == tokens(two)
    True
    """
    normaliser = _Normaliser(_local_names(function))
    normaliser.visit(function.args)
    for statement in _without_docstring(function.body):
        statement = _DeadCode().visit(copy.deepcopy(statement))
        if statement is not None:
            for kept in statement if isinstance(statement, list) else [statement]:
                normaliser.visit(kept)
    return normaliser.tokens


def functions(source: str) -> list[tuple[str, list[str]]]:
    """Every function defined in some source (methods and nested ones too, each definition of a name
    on its own), as (name, tokens).

    Parameters
    ----------
    source : str
        Python source; text that does not parse has none.

    Returns
    -------
    list of (str, list of str)

    Examples
    --------
    >>> [name for name, _ in functions("def f():\\n    def g():\\n        pass\\n    return g\\ndef f():\\n    pass")]
    ['f', 'f', 'g']
    """
    return _functions(source) or []


def _functions(source: str) -> list | None:
    """:func:`functions`, or None for source that does not parse or is nested too deep to read."""
    tree = parse(source)
    if tree is None:
        return None
    depth = sys.getrecursionlimit()
    sys.setrecursionlimit(max(depth, 20_000))  # a long expression is deep as a tree; reading it recurses
    try:
        return [(node.name, tokens(node)[:MAXIMUM_TOKENS]) for node in ast.walk(tree)
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))]
    except (RecursionError, MemoryError):
        return None
    finally:
        sys.setrecursionlimit(depth)


# the compile flags that change what parses (Python's own "barry_as_FLUFL" future, top-level await)
_FLAGS = (0, 0x400000, ast.PyCF_ALLOW_TOP_LEVEL_AWAIT)


def parse(source: str) -> ast.Module | None:
    """Some source as a syntax tree, parsed as ``compile`` may have been asked to (with the flags that
    change what parses); None when it does not parse at all.

    Parameters
    ----------
    source : str
        Python source.

    Returns
    -------
    ast.Module or None

    Examples
    --------
    >>> parse("x = 1 <> 2") is not None, parse("x = (")
    (True, None)
    """
    for flags in _FLAGS:
        try:
            return compile(source, "<answer>", "exec", ast.PyCF_ONLY_AST | flags, dont_inherit=True)
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
    return None


def embedded_sources(source: str) -> list[str]:
    """The string constants of some source that are themselves Python with a function in it (code
    pasted into a string to be ``exec``-ed).

    Parameters
    ----------
    source : str
        Python source.

    Returns
    -------
    list of str

    Examples
    --------
    >>> embedded_sources('code = "def f(x):\\\\n    return x"\\nexec(code)')
    ['def f(x):\\n    return x']
    """
    tree = parse(source)
    if tree is None:
        return []
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and "def " in node.value:
            if functions(node.value):
                found.append(node.value)
    return found


@functools.lru_cache(maxsize=64)
def _file_functions(path: str, only: str = "") -> tuple:
    stem = Path(path).stem
    try:
        source = Path(path).read_text()
    except OSError:
        return ()
    return tuple((f"{stem}.{name}", tuple(found)) for name, found in functions(source)
                 if len(found) >= MINIMUM_TOKENS and (not only or name == only))


def references(files) -> list[tuple[str, tuple]]:
    """The package's functions in some source files, long enough to compare.

    Parameters
    ----------
    files : iterable of str
        Paths of ``.py`` files, or ``path:function`` for one function of a file (other entries are
        skipped).

    Returns
    -------
    list of (str, tuple of str)
        ``module.function`` and its tokens.

    Examples
    --------
    >>> from irb140.exercises.feedback import own
    >>> any(name == "rnea.rnea" for name, _ in references(own("rnea")))
    True
    """
    chosen = [(str(entry), "") if str(entry).endswith(".py") else tuple(str(entry).rsplit(":", 1))
              for entry in sorted(files) if str(entry).endswith(".py") or ".py:" in str(entry)]
    return [found for path, only in chosen for found in _file_functions(path, only)]


def likeness(mine: list[str], reference: list[str]) -> float:
    """How much of a reference function a student's function is: the larger of difflib's ratio of the
    two (1 for the same tree) and the share of the reference found, in order, in the student's
    (1 for a copy with anything added; only for a function at most four times the reference's length).

    Parameters
    ----------
    mine, reference : list of str
        Tokens of the student's function and of the reference.

    Returns
    -------
    float

    Examples
    --------
    >>> likeness(["a", "b", "c", "d"], ["a", "b", "c", "e"])
    0.75
    >>> likeness(["a", "x", "b", "y", "c", "z"], ["a", "b", "c"])
    1.0
    """
    matcher = difflib.SequenceMatcher(None, mine, reference, autojunk=False)
    if len(mine) > 4 * len(reference):  # a long function holds much of any short one by chance
        return matcher.ratio()
    found = sum(block.size for block in matcher.get_matching_blocks())
    return max(matcher.ratio(), found / len(reference))


def closest(sources, reference_functions: list[tuple[str, tuple]], at_least: float = 0.0) -> Likeness | None:
    """The student function in ``sources`` most like one of ``reference_functions`` (None when no
    function is long enough to compare, or none is ``at_least`` that alike). With ``at_least``,
    pairs that cannot reach it are skipped on a cheap bound, and the first pair that reaches it is
    the answer (grading needs one copy, not the closest).

    Parameters
    ----------
    sources : iterable of str
        The student's answer cell and whatever source it compiled while it ran.
    reference_functions : list
        What :func:`references` gives (or a solution's functions as the same pairs).
    at_least : float
        The likeness that matters.

    Returns
    -------
    Likeness or None

    Examples
    --------
    >>> from irb140.exercises.feedback import own
    >>> source = Path(next(path for path in own("rnea") if path.endswith("/rnea.py"))).read_text()
    >>> print(closest([source], references(own("rnea"))).ratio)
    1.0
    """
    best = None
    seen = set()
    mine = []
    for source in sources:
        read = _functions(source)
        if read is None:  # it compiled in the sandbox, so something made it unreadable here: no copy hides so
            return UNREADABLE
        mine += [(name, found) for text in [source, *embedded_sources(source)]
                 for name, found in (read if text is source else functions(text)) if len(found) >= MINIMUM_TOKENS]
    counted_references = [(reference, theirs, _counter(theirs)) for reference, theirs in reference_functions]
    for name, found in mine:
        if tuple(found) in seen:
            continue
        seen.add(tuple(found))
        counted = collections.Counter(found)
        for reference, theirs, counted_theirs in counted_references:
            if len(found) < 0.5 * len(theirs):
                continue
            common = sum((counted & counted_theirs).values())  # in any order: an upper bound, cheap
            bound = max(common / len(theirs), 2 * common / (len(found) + len(theirs)))
            if bound < max(best.ratio if best else 0.0, at_least, 0.5):
                continue
            value = likeness(found, theirs)
            if best is None or value > best.ratio:
                best = Likeness(name, reference, round(value, 3))
                if at_least and value >= at_least:
                    return best
    return best if best is None or best.ratio >= at_least else None


UNREADABLE = Likeness("(source it ran)", "nothing the copy check can read (an encoding, a compile flag, or nesting it "
                                         "cannot follow)", 1.0)
"""What :func:`closest` says of source that ran but does not parse here: it counts as a copy."""


@functools.lru_cache(maxsize=4096)
def _counter(tokens_of: tuple) -> collections.Counter:
    return collections.Counter(tokens_of)


__all__ = ["COPY", "Likeness", "MAXIMUM_TOKENS", "MINIMUM_TOKENS", "UNREADABLE", "closest", "embedded_sources", "functions", "likeness", "parse", "references",
           "tokens"]
