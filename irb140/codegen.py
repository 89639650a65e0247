"""From expressions to fast numeric functions: the paper's ``matlabFunction`` step.

Two sources of code, both through common-subexpression elimination (CSE):

* ``M(q)``, ``Cqd(q, qd)`` and ``G(q)`` are generated from the derived model's own expressions
  (what the paper's ``matlabFunction`` does): whatever the model says, these say;
* ``tau(q, qd, qdd)`` is generated from the RNEA run once on symbols as a *straight-line
  program*: every intermediate vector (velocities, accelerations, forces, moments) gets a name
  instead of being expanded, which keeps the operation count linear in the number of links
  (about 550 operations for the IRB 140's tau, against about 4,000 for the expanded
  M qdd + C qd + G after CSE). :func:`irb140.verify.check_model` checks that the two agree.

Every function accepts one state of shape (n,) or a batch of shape (n, N) (samples along the
last axis) and checks its input.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter

from .kinematics import check_joint_array, link_constants
from .native import compile_library, CompilerMissing, load_compiled
from .ring import TrigRing
from .robot import Robot
from .rnea import rnea_generic
from .symbols import joint_symbols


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
    def used_symbols(self) -> set:
        """Every symbol the definitions and outputs refer to."""
        return set().union(*(e.free_symbols for _, e in self.definitions),
                           *(sp.sympify(o).free_symbols for o in self.outputs))

    @property
    def operation_count(self) -> int:
        """Operations (SymPy's ``count_ops``), one per cosine or sine of a joint angle included."""
        used = self.used_symbols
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
    parts, partial_sums = (sp.Symbol(f"p{k}") for k in range(10**9)), []
    steps = [(symbol, _split_sum(expr, parts, partial_sums)) for symbol, expr in steps]
    results = [_split_sum(expr, parts, partial_sums) for expr in reduced[len(kept):]]
    return Program(tuple(inputs), tuple(_in_dependency_order(steps + partial_sums)), tuple(results), trig)


SUM_CHUNK = 64  # terms per partial sum: a long sum printed on one line is too deep for Python's compiler


def _split_sum(expr, names, steps: list):
    """``expr`` with its long top-level sums cut into named partial sums (appended to ``steps``)."""
    expr = sp.sympify(expr)
    while expr.is_Add and len(expr.args) > SUM_CHUNK:
        args = expr.args
        chunks = []
        for start in range(0, len(args), SUM_CHUNK):
            symbol = next(names)
            steps.append((symbol, sp.Add(*args[start:start + SUM_CHUNK])))
            chunks.append(symbol)
        expr = sp.Add(*chunks)
    return expr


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
            # sorted: set order changes between processes, and the source must not (the compiled cache)
            stack.extend((d, False) for d in sorted(by_symbol[symbol].free_symbols, key=str)
                         if d in by_symbol and d not in done)
    return ordered


def rnea_program(robot: Robot, accelerations: bool = True, gravity: bool = True) -> Program:
    """The RNEA (eqs. 14-22) on symbols as straight-line code for tau(q, qd, qdd).

    With ``accelerations=False, gravity=False`` it computes C(q, qd) qd, with inputs (q, qd).
    """
    n = robot.dof
    _, qd, qdd = joint_symbols(n)
    qd, qdd = list(qd), list(qdd) if accelerations else [0] * n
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
    n = len(q)
    allowed = {f"{argument}{i + 1}" for argument in inputs for i in range(n)}
    for k, expression in enumerate(expressions):
        stray = sorted(str(s) for s in sp.sympify(expression).free_symbols if str(s) not in allowed)
        if stray:  # c1, s1, x0 ... are generation's own names: a model's expression must not bring them
            raise ValueError(f"code generation: expression {k} uses {stray[:5]}, which are not inputs of "
                             f"{', '.join(inputs)} for {n} joints; refusing to generate code from it")
    trig = _trig_symbols(n)
    mapping = {}
    for x, (c, s) in zip(q, trig):
        mapping[sp.cos(x)] = c
        mapping[sp.sin(x)] = s
    rewritten = [sp.sympify(e).xreplace(mapping) for e in expressions]
    return _optimise(inputs, [], rewritten, trig)


def polynomial_program(trig: TrigRing, polynomials: Sequence, inputs=("q",)) -> Program:
    """Straight-line code from canonical ring elements directly: the ring's generators s_i, c_i are
    the program's trigonometric symbols, so no cos/sin expressions are built only to be rewritten
    back (the program equals :func:`expression_program`'s of the same entries)."""
    if trig.parameters:
        raise ValueError(f"code generation: parameters {[str(p) for p in trig.parameters][:5]} are symbols; "
                         "substitute numbers first (DynamicsModel.subs)")
    pairs = _trig_symbols(trig.n)
    _, qd, qdd = trig.symbols
    generators = [s for _, s in pairs] + [c for c, _ in pairs] + list(qd) + list(qdd)
    return _optimise(inputs, [], [trig.expression(poly, generators) for poly in polynomials], pairs)


def check_symbols(program: Program, n: int):
    """Refuse a program whose free symbols are not exactly its own: the inputs' entries (q1..qn,
    ...), c_i/s_i and the names it defines. A symbol's name is printed into the generated code
    as it is, so a name from elsewhere must never get that far."""
    allowed = {f"{argument}{i + 1}" for argument in program.inputs for i in range(n)}
    allowed |= {str(symbol) for pair in program.trig for symbol in pair}
    defined = [str(symbol) for symbol, _ in program.definitions]
    identifier = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
    unknown = sorted(name for name in {str(s) for s in program.used_symbols} - allowed - set(defined))
    bad = [name for name in defined if not identifier.match(name)]
    if unknown or bad:
        raise ValueError(f"code generation: symbols {(unknown + bad)[:5]} are not inputs of "
                         f"{', '.join(program.inputs)} for {n} joints; refusing to generate code from them")


def numpy_source(name: str, program: Program, n: int, shape: tuple[int, ...]) -> str:
    """Python source of a function ``name(*inputs)`` returning an array of ``shape + batch``."""
    check_symbols(program, n)
    printer = NumPyPrinter({"fully_qualified_modules": True})
    lines = [f"def {name}({', '.join(program.inputs)}):"]
    for argument in program.inputs:  # q -> q1, q2, ...; rows of a batch unpack the same way
        lines.append(f"    {', '.join(f'{argument}{i + 1}' for i in range(n))}, = {argument}")
    used = program.used_symbols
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


# --- the compiled backend: the C printer (building and loading the library: irb140.native) ----------

BACKENDS = ("numpy", "c")


C_BLOCK = 64  # samples per block: checks and trigonometry first, then the arithmetic
C_HEADER = """#include <math.h>
#include <stdint.h>
#include <string.h>

/* finiteness by the exponent bits: -ffast-math lets the compiler assume isfinite() is true */
static inline int finite_bits(double x) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return (bits & 0x7ff0000000000000ULL) != 0x7ff0000000000000ULL;
}
"""


def c_source(name: str, program: Program, n: int, shape: tuple[int, ...]) -> str:
    """C source of ``long name(const double *q, ..., double *out, long count)``.

    Arrays are (joint, sample) in C order: element (j, k) of a batch of ``count`` samples is at
    ``j * count + k``; the outputs likewise, with their ``shape`` flattened in front. Samples go
    in blocks: one loop checks the inputs, one SIMD loop per cosine or sine (with -ffast-math,
    glibc's vector math library evaluates 4 or 8 at once), then one SIMD loop (no calls, no
    branches) does the arithmetic. Blocks are shared out over threads by OpenMP when the compiler
    has it. It returns the number of samples with a NaN or infinite input, so that the caller
    can refuse them without a separate pass over the data. ``name_single(in, out)`` does one
    sample whose inputs lie one after the other in ``in``.
    """
    check_symbols(program, n)
    printer = C99CodePrinter()
    arguments = ", ".join(f"const double *restrict {a}" for a in program.inputs)
    used = program.used_symbols
    trig = [(i, str(symbol), function) for i, (c, s) in enumerate(program.trig)
            for symbol, function in ((c, "cos"), (s, "sin")) if symbol in used]
    finite = " && ".join(f"finite_bits({argument}[{i} * count + k])" for argument in program.inputs for i in range(n))
    lines = [f"long {name}({arguments}, double *restrict out, long count) {{",
             "    long bad = 0;",
             "    #pragma omp parallel for schedule(static) reduction(+:bad) if(count > 4096)",
             f"    for (long start = 0; start < count; start += {C_BLOCK}) {{",
             f"        const long size = count - start < {C_BLOCK} ? count - start : {C_BLOCK};"]
    lines += [f"        double {symbol}_[{C_BLOCK}];" for _, symbol, _ in trig]
    lines += ["        for (long b = 0; b < size; ++b) {", "            const long k = start + b;",
              f"            bad += !({finite});", "        }"]
    for i, symbol, function in trig:
        lines += ["        #pragma omp simd", "        for (long b = 0; b < size; ++b)",
                  f"            {symbol}_[b] = {function}(q[{i} * count + start + b]);"]
    lines += ["        #pragma omp simd", "        for (long b = 0; b < size; ++b) {",
              "            const long k = start + b;"]
    used_names = {str(symbol) for symbol in used}  # by name: the model's symbols are real=True ones
    for argument in program.inputs:
        for i in range(n):
            if f"{argument}{i + 1}" in used_names:
                lines.append(f"            const double {argument}{i + 1} = {argument}[{i} * count + k];")
    lines += [f"            const double {symbol} = {symbol}_[b];" for _, symbol, _ in trig]
    for symbol, expr in program.definitions:
        lines.append(f"            const double {symbol} = {printer.doprint(sp.sympify(expr).evalf(17))};")
    for index, expr in enumerate(program.outputs):
        lines.append(f"            out[{index} * count + k] = {printer.doprint(sp.sympify(expr).evalf(17))};")
    lines += ["        }", "    }", "    return bad;", "}", ""]
    pointers = ", ".join(f"in + {k * n}" for k in range(len(program.inputs)))
    lines += [f"long {name}_single(const double *restrict in, double *restrict out) {{",
              f"    return {name}({pointers}, out, 1);", "}", ""]
    return "\n".join(lines)


ARGUMENTS = {"M": ("q",), "G": ("q",), "Cqd": ("q", "qd"), "tau": ("q", "qd", "qdd")}
CHUNK = 2048  # samples per NumPy evaluation of a large batch


@dataclass(frozen=True)
class NumericDynamics:
    """Numeric callables of a derived model. Each takes arrays of shape (n,) or (n, N).

    ``M(q)`` -> (n, n[, N]); ``Cqd(q, qd)``, ``G(q)`` -> (n[, N]), evaluating the model's own
    expressions; ``tau(q, qd, qdd)`` -> (n[, N]), the RNEA's straight-line program (fast; checked
    against M qdd + Cqd + G by :func:`irb140.verify.check_model`).
    ``sources`` holds the generated code and ``operation_counts`` its size after CSE.
    """

    dof: int
    functions: dict
    sources: dict
    operation_counts: dict
    backend: str = "numpy"

    def _call(self, name: str, *arrays):
        names = ARGUMENTS[name]
        if self.backend == "c" and len({np.shape(a) for a in arrays}) == 1 and all(
                type(a) is np.ndarray and a.dtype == np.float64 and a.ndim in (1, 2) and a.shape[0] == self.dof
                for a in arrays):
            out = self.functions[name](*arrays)  # the C code checks for NaN and infinity itself
            if out is not None:
                return out
        checked = [check_joint_array(a, self.dof, label) for a, label in zip(arrays, names)]
        if len({a.shape for a in checked}) > 1:
            raise ValueError(f"{', '.join(names)}: shapes differ ({[a.shape for a in checked]}); give equal shapes")
        function = self.functions[name]
        samples = checked[0].shape[1] if checked[0].ndim == 2 else 0
        if self.backend != "numpy" or samples <= CHUNK:
            return function(*checked)
        # NumPy makes a temporary array per operation: in chunks they stay in the CPU cache
        first = function(*[a[:, :CHUNK] for a in checked])
        out = np.empty(first.shape[:-1] + (samples,))
        out[..., :CHUNK] = first
        for start in range(CHUNK, samples, CHUNK):
            out[..., start:start + CHUNK] = function(*[a[:, start:start + CHUNK] for a in checked])
        return out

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
        """Inverse dynamics tau = M qdd + C qd + G, by the RNEA's straight-line program."""
        return self._call("tau", q, qd, qdd)


def numeric_dynamics(model, backend: str = "numpy") -> NumericDynamics:
    """Generate the numeric functions of a :class:`irb140.dynamics_model.DynamicsModel`: M, Cqd and G
    from the model's own expressions, tau from the RNEA's straight-line program.

    ``backend="numpy"`` (always available) evaluates the generated expressions on arrays;
    ``backend="c"`` compiles the same expressions as C (cached after the first build, OpenMP when
    the compiler has it). Without a working C compiler it says so once (a warning) and falls back
    to NumPy; ``NumericDynamics.backend`` tells which one is in use.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend: {backend!r} is not available; use one of {BACKENDS}")
    if model.robot.is_symbolic:
        raise ValueError(f"robot {model.robot.name!r} has symbolic parameters; numeric functions need numbers: "
                         "substitute them first (DynamicsModel.subs)")
    n = model.dof
    if model.polynomials is not None:  # canonical: from the terms themselves
        trig, poly = model.robot.ring(), model.polynomials
        programs = {
            "M": (polynomial_program(trig, [poly["M", max(i, j), min(i, j)] for i in range(n) for j in range(n)]),
                  (n, n)),
            "G": (polynomial_program(trig, [poly["G", i] for i in range(n)]), (n,)),
            "Cqd": (polynomial_program(trig, [poly["Cqd", i] for i in range(n)], inputs=("q", "qd")), (n,)),
        }
    else:
        programs = {
            "M": (expression_program([model.M[i, j] for i in range(n) for j in range(n)], model.q), (n, n)),
            "G": (expression_program(list(model.G), model.q), (n,)),
            "Cqd": (expression_program(list(model.Cqd), model.q, inputs=("q", "qd")), (n,)),
        }
    programs["tau"] = (rnea_program(model.robot), (n,))
    counts = {name: program.operation_count for name, (program, _) in programs.items()}
    if backend == "c":
        source = C_HEADER + "\n" + "\n".join(
            c_source(name, program, n, shape) for name, (program, shape) in programs.items())
        try:
            library = compile_library(source)  # opened and checked
        except CompilerMissing as error:
            warnings.warn(f"compiled backend unavailable ({error}); using the numpy backend", stacklevel=2)
        else:
            functions = {name: load_compiled(library, name, len(program.inputs), n, shape)
                         for name, (program, shape) in programs.items()}
            return NumericDynamics(n, functions, {"c": source}, counts, "c")
    sources = {name: numpy_source(name, program, n, shape) for name, (program, shape) in programs.items()}
    functions = {name: compile_source(source, name) for name, source in sources.items()}
    return NumericDynamics(n, functions, sources, counts, "numpy")

__all__ = [
    "ARGUMENTS", "BACKENDS", "C_BLOCK", "C_HEADER", "c_source", "check_symbols", "CHUNK", "compile_source",
    "expression_program", "numeric_dynamics", "NumericDynamics", "numpy_source", "polynomial_program", "Program",
    "rnea_program",
    "SUM_CHUNK",
]
