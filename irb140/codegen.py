"""From expressions to fast numeric functions: the paper's ``matlabFunction`` step.

Two sources of code, both through common-subexpression elimination (CSE):

* ``M(q)`` and ``G(q)`` are generated from the derived model's own expressions;
* ``tau(q, qd, qdd)`` and ``Cqd(q, qd)`` are generated from the RNEA run once on symbols as a
  *straight-line program*: every intermediate vector (velocities, accelerations, forces,
  moments) gets a name instead of being expanded, which keeps the operation count linear in the
  number of links (about 550 operations for the IRB 140's tau, against about 4,000 for the
  expanded M qdd + C qd + G after CSE).

Every function accepts one state of shape (n,) or a batch of shape (n, N) (samples along the
last axis) and checks its input.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from .kinematics import check_joint_array, link_constants
from .models import Robot
from .rnea import rnea_generic


@dataclass(frozen=True)
class Program:
    """Straight-line code: ``definitions`` (symbol, expression) in order, then ``outputs``.

    ``inputs`` are the argument names, each a vector of joint values; ``trig`` maps the symbols
    c_i, s_i to the joint index whose cosine/sine they stand for.
    """

    inputs: tuple[str, ...]
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]
    trig: tuple[tuple[sp.Symbol, sp.Symbol], ...]  # (c_i, s_i) per joint

    @property
    def operation_count(self) -> int:
        """Operations (SymPy's ``count_ops``), one per cosine or sine of a joint angle included."""
        used = set().union(*(e.free_symbols for _, e in self.definitions), *(sp.sympify(o).free_symbols for o in self.outputs))
        trig_calls = sum(1 for pair in self.trig for symbol in pair if symbol in used)
        return trig_calls + sum(int(sp.count_ops(e)) for _, e in self.definitions) + sum(
            int(sp.count_ops(o)) for o in self.outputs)


def _trig_symbols(n: int):
    return tuple((sp.Symbol(f"c{i + 1}"), sp.Symbol(f"s{i + 1}")) for i in range(n))


def _optimise(inputs, definitions, outputs, trig) -> Program:
    """Drop definitions nothing uses, then CSE over the rest."""
    needed = set().union(*(sp.sympify(o).free_symbols for o in outputs))
    kept = []
    for symbol, expr in reversed(definitions):
        if symbol in needed:
            kept.append((symbol, expr))
            needed |= expr.free_symbols
    kept.reverse()
    names = (sp.Symbol(f"x{k}") for k in range(10**9))
    replacements, reduced = sp.cse([e for _, e in kept] + [sp.sympify(o) for o in outputs], symbols=names)
    steps = list(replacements) + [(symbol, reduced[k]) for k, (symbol, _) in enumerate(kept)]
    return Program(tuple(inputs), tuple(_in_dependency_order(steps)), tuple(reduced[len(kept):]), trig)


def _in_dependency_order(steps):
    """Order definitions so that each comes after those it uses (CSE temporaries and named RNEA
    results refer to each other both ways)."""
    by_symbol = dict(steps)
    ordered, done = [], set()
    for root, _ in steps:
        stack = [(root, False)]
        while stack:
            symbol, expanded = stack.pop()
            if symbol in done:
                continue
            if expanded:
                done.add(symbol)
                ordered.append((symbol, by_symbol[symbol]))
                continue
            stack.append((symbol, True))
            stack.extend((d, False) for d in by_symbol[symbol].free_symbols if d in by_symbol and d not in done)
    return ordered


def rnea_program(robot: Robot, accelerations: bool = True, gravity: bool = True) -> Program:
    """The RNEA (eqs. 14-22) on symbols as straight-line code for tau(q, qd, qdd).

    With ``accelerations=False, gravity=False`` it computes C(q, qd) qd, with inputs (q, qd).
    """
    n = robot.dof
    qd = [sp.Symbol(f"qd{i + 1}") for i in range(n)]
    qdd = [sp.Symbol(f"qdd{i + 1}") for i in range(n)] if accelerations else [0] * n
    trig = _trig_symbols(n)
    definitions: list = []

    def name_each(vector):
        named = []
        for value in vector:
            value = sp.sympify(value)
            if value.is_Atom:
                named.append(value)
            else:
                symbol = sp.Symbol(f"r{len(definitions)}")
                definitions.append((symbol, value))
                named.append(symbol)
        return named

    tau = rnea_generic(robot, link_constants(robot, lambda x: x), [c for c, _ in trig], [s for _, s in trig],
                       qd, qdd, list(robot.gravity) if gravity else [0, 0, 0], keep=name_each)
    inputs = ("q", "qd", "qdd") if accelerations else ("q", "qd")
    return _optimise(inputs, definitions, tau, trig)


def expression_program(expressions: Sequence[sp.Expr], q: Sequence[sp.Symbol], inputs=("q",)) -> Program:
    """Straight-line code for expressions in cos q_i, sin q_i (and the rate symbols)."""
    trig = _trig_symbols(len(q))
    mapping = {}
    for x, (c, s) in zip(q, trig):
        mapping[sp.cos(x)] = c
        mapping[sp.sin(x)] = s
    rewritten = [sp.sympify(e).xreplace(mapping) for e in expressions]
    return _optimise(inputs, [], rewritten, trig)


def numpy_source(name: str, program: Program, n: int, shape: tuple[int, ...]) -> str:
    """Python source of a function ``name(*inputs)`` returning an array of ``shape + batch``."""
    printer = NumPyPrinter({"fully_qualified_modules": True})
    lines = [f"def {name}({', '.join(program.inputs)}):"]
    for argument in program.inputs:  # q -> q1, q2, ...; rows of a batch unpack the same way
        lines.append(f"    {', '.join(f'{argument}{i + 1}' for i in range(n))}, = {argument}")
    used = set().union(*(e.free_symbols for _, e in program.definitions),
                       *(sp.sympify(o).free_symbols for o in program.outputs))
    for i, (c, s) in enumerate(program.trig):
        if c in used:
            lines.append(f"    {c} = numpy.cos(q{i + 1})")
        if s in used:
            lines.append(f"    {s} = numpy.sin(q{i + 1})")
    for symbol, expr in program.definitions:
        lines.append(f"    {symbol} = {printer.doprint(expr)}")
    lines.append(f"    out = numpy.empty({shape!r} + numpy.shape(q1))")
    index = np.ndindex(*shape)
    for position, expr in zip(index, program.outputs):
        lines.append(f"    out[{', '.join(map(str, position))}] = {printer.doprint(expr)}")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def compile_source(source: str, name: str) -> Callable:
    """Turn generated source into a function (our own generated code, never user input)."""
    namespace = {"numpy": np}
    exec(compile(source, f"<irb140 generated {name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]


@dataclass(frozen=True)
class NumericDynamics:
    """Numeric callables of a derived model. Each takes arrays of shape (n,) or (n, N).

    ``M(q)`` -> (n, n[, N]); ``Cqd(q, qd)``, ``G(q)`` -> (n[, N]); ``tau(q, qd, qdd)`` -> (n[, N]).
    ``sources`` holds the generated code and ``operation_counts`` its size after CSE.
    """

    dof: int
    functions: dict
    sources: dict
    operation_counts: dict

    def _call(self, name: str, *arrays):
        names = {"M": ("q",), "G": ("q",), "Cqd": ("q", "qd"), "tau": ("q", "qd", "qdd")}[name]
        checked = [check_joint_array(a, self.dof, label) for a, label in zip(arrays, names)]
        if len({a.shape for a in checked}) > 1:
            raise ValueError(f"{', '.join(names)}: shapes differ ({[a.shape for a in checked]}); give equal shapes")
        return self.functions[name](*checked)

    def M(self, q):
        """The mass matrix M(q)."""
        return self._call("M", q)

    def Cqd(self, q, qd):
        """The Coriolis and centrifugal torques C(q, qd) qd."""
        return self._call("Cqd", q, qd)

    def G(self, q):
        """The gravity torques G(q)."""
        return self._call("G", q)

    def tau(self, q, qd, qdd):
        """Inverse dynamics tau = M qdd + C qd + G."""
        return self._call("tau", q, qd, qdd)


def numeric_dynamics(model, backend: str = "numpy") -> NumericDynamics:
    """Generate the numeric functions of a :class:`irb140.derive.DynamicsModel`."""
    if backend != "numpy":
        raise ValueError(f"backend: {backend!r} is not available; use 'numpy'")
    n = model.dof
    mass_entries = [model.M[i, j] for i in range(n) for j in range(n)]
    programs = {
        "M": (expression_program(mass_entries, model.q), (n, n)),
        "G": (expression_program(list(model.G), model.q), (n,)),
        "Cqd": (rnea_program(model.robot, accelerations=False, gravity=False), (n,)),
        "tau": (rnea_program(model.robot), (n,)),
    }
    sources = {name: numpy_source(name, program, n, shape) for name, (program, shape) in programs.items()}
    functions = {name: compile_source(source, name) for name, source in sources.items()}
    counts = {name: program.operation_count for name, (program, _) in programs.items()}
    return NumericDynamics(n, functions, sources, counts)
