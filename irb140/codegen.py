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

import ctypes
import hashlib
import json
import re
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter

from .drives import solve_accel
from .horner import TermProgram, horner_program
from .tape import rnea_program
from .kinematics import check_joint_array
from .native import compile_library, CompilerMissing, load_compiled, load_single, NO_MEMORY, single_call
from .ring import TrigRing
from .symbols import model_entries


@dataclass(frozen=True)
class Program:
    """Straight-line code: ``definitions`` (symbol, expression) in order, then ``outputs``.

    Parameters
    ----------
    inputs : tuple of str
        The argument names, each a vector of joint values.
    definitions : tuple of (sympy.Symbol, sympy.Expr)
        The common subexpressions, each defined once.
    outputs : tuple of sympy.Expr
        The results, in terms of the inputs and the definitions.
    trig : tuple of (sympy.Symbol, sympy.Symbol)
        The symbols (c_i, s_i) standing for joint i's cosine and sine.

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> expression_program([sp.cos(q[0]) * sp.sin(q[1])], q).trig
    ((c1, s1), (c2, s2))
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


def expression_program(expressions: Sequence[sp.Expr], q: Sequence[sp.Symbol], inputs=("q",)) -> Program:
    """Straight-line code (common subexpressions eliminated) for expressions in cos q_i, sin q_i and the rate symbols.

    Parameters
    ----------
    expressions : sequence of sympy.Expr
        The outputs, in order.
    q : sequence of sympy.Symbol
        The joint angles q1..qn.
    inputs : tuple of str
        The argument names (``("q",)``, ``("q", "qd")``, ...), each a vector of joint values.

    Returns
    -------
    Program

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> expression_program([sp.cos(q[0]) * sp.sin(q[1])], q).outputs
    (c1*s2,)
    """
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


def polynomial_program(trig: TrigRing, polynomials: Sequence, inputs=("q",)) -> TermProgram:
    """Straight-line code from canonical ring elements directly, without SymPy.

    The ring's generators s_i, c_i are the program's trigonometric names, the rates qd_i, qdd_i
    (and a prismatic joint's q_i) its inputs; each entry is factored by the greedy multivariate
    Horner scheme of :mod:`irb140.horner`, sub-polynomials shared between entries named once:
    the numerical phase of Algorithm 1, generated in a fraction of the time SymPy's CSE took, in
    fewer operations.

    Parameters
    ----------
    trig : TrigRing
        The ring the polynomials live in.
    polynomials : sequence
        Canonical elements (a model's M, Cqd or G entries).
    inputs : tuple of str
        The argument names.

    Returns
    -------
    TermProgram

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> trig, _, _, gravity = derive(planar_2link()).canonical_ring()
    >>> polynomial_program(trig, gravity).inputs
    ('q',)
    """
    if trig.parameters:
        raise ValueError(f"code generation: parameters {[str(p) for p in trig.parameters][:5]} are symbols; "
                         "substitute numbers first (DynamicsModel.subs)")
    n = trig.n
    names = ([f"s{i + 1}" for i in range(n)] + [f"c{i + 1}" for i in range(n)] + [f"qd{i + 1}" for i in range(n)]
             + [f"qdd{i + 1}" for i in range(n)] + [f"q{i + 1}" for i in trig.prismatic])
    pairs = tuple((f"c{i + 1}", f"s{i + 1}") for i in range(n))
    return horner_program([dict(trig.terms(poly)) for poly in polynomials], names, tuple(inputs), pairs)


def check_symbols(program: Program, n: int):
    """Refuse a program whose free symbols are not exactly its own.

    Allowed are the inputs' entries (q1..qn, qd1..qdn, ...), c_i/s_i and the names the program
    defines. A symbol's name is printed into the generated code as it is, so a name from
    elsewhere must never get that far.

    Parameters
    ----------
    program : Program
        The program to check.
    n : int
        The number of joints.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        Naming up to five symbols that are not the program's own.

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> program = expression_program([sp.cos(q[0])], q)
    >>> check_symbols(program, 2)
    >>> check_symbols(Program(("q",), (), (sp.Symbol("os"),), program.trig), 2)
    Traceback (most recent call last):
    ...
    ValueError: code generation: symbols ['os'] are not inputs of q for 2 joints; refusing to generate code from them
    """
    allowed = {f"{argument}{i + 1}" for argument in program.inputs for i in range(n)}
    allowed |= {str(symbol) for pair in program.trig for symbol in pair}
    defined = [str(symbol) for symbol, _ in program.definitions]
    identifier = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
    unknown = sorted(name for name in {str(s) for s in program.used_symbols} - allowed - set(defined))
    bad = [name for name in defined if not identifier.match(name)]
    if unknown or bad:
        raise ValueError(f"code generation: symbols {(unknown + bad)[:5]} are not inputs of "
                         f"{', '.join(program.inputs)} for {n} joints; refusing to generate code from them")


def numpy_source(name: str, program: Program | TermProgram, n: int, shape: tuple[int, ...]) -> str:
    """Python source of a function ``name(*inputs)`` returning an array of ``shape + batch``.

    Parameters
    ----------
    name : str
        The function's name.
    program : Program
        The straight-line code (checked by :func:`check_symbols` first).
    n : int
        The number of joints.
    shape : tuple of int
        The shape of one sample's output.

    Returns
    -------
    str
        Source for :func:`compile_source`.

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> print(numpy_source("f", expression_program([sp.cos(q[0])], q), 2, (1,)))
    def f(q):
        q1, q2, = q
        c1 = numpy.cos(q1)
        out = numpy.empty((1,) + numpy.shape(q1))
        out[0] = c1
        return out
    <BLANKLINE>
    """
    if isinstance(program, TermProgram):
        return _numpy_text(name, program, n, shape)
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


def _numpy_text(name: str, program: TermProgram, n: int, shape: tuple[int, ...]) -> str:
    """:func:`numpy_source` of a :class:`~irb140.horner.TermProgram`, whose text is already Python."""
    lines = [f"def {name}({', '.join(program.inputs)}):"]
    for argument in program.inputs:
        lines.append(f"    {', '.join(f'{argument}{i + 1}' for i in range(n))}, = {argument}")
    for i, (c, s) in enumerate(program.trig):
        lines += [f"    {c} = numpy.cos(q{i + 1})"] * (c in program.used)
        lines += [f"    {s} = numpy.sin(q{i + 1})"] * (s in program.used)
    definitions, outputs = _inlined(program)
    lines += [f"    {symbol} = {text}" for symbol, text in definitions]
    lines.append(f"    out = numpy.empty({shape!r} + numpy.shape(q1))")
    for position, text in zip(np.ndindex(*shape), outputs):
        lines.append(f"    out[{', '.join(map(str, position))}] = {text}")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # a name in a program's text (also the "e" of 1e-05: no name)
INLINE_DEPTH = 24  # parentheses at most: Python's parser refuses about 200


def _inlined(program: TermProgram) -> tuple[list, list]:
    """A term program's definitions and outputs with each name used once written into its one
    user, the Horner scheme's x names and the RNEA tape's r names alike: NumPy keeps a whole array
    per name, and thousands of them outgrow the CPU cache (C qd of the IRB 140: 0.35 M samples/s
    so, 0.49 M with the single uses inlined; tau of the 7-joint Panda over 20,000 samples 13.3 ms
    instead of 38.2 ms with its tape's names inlined too, on the same loaded machine)."""
    uses: dict = {}
    for text in [text for _, text in program.definitions] + list(program.outputs):
        for used in _IDENTIFIER.findall(text):
            uses[used] = uses.get(used, 0) + 1
    pending: dict = {}  # name -> (its text, its depth of parentheses): written into its user
    kept = []

    def expanded(text: str) -> tuple[str, int]:
        depth = 0

        def inline(match):
            nonlocal depth
            if match.group() not in pending:
                return match.group()
            inner, inner_depth = pending.pop(match.group())
            depth = max(depth, inner_depth + 1)
            return f"({inner})"
        return _IDENTIFIER.sub(inline, text), depth

    for symbol, text in program.definitions:
        text, depth = expanded(text)
        if uses.get(symbol) == 1 and symbol not in program.outputs and depth < INLINE_DEPTH:
            pending[symbol] = (text, depth)
        else:
            kept.append((symbol, text))
    return kept, [expanded(text)[0] for text in program.outputs]


def compile_source(source: str, name: str) -> Callable:
    """Turn generated Python source into a function (the package's own generated code, never user input).

    Parameters
    ----------
    source : str
        Source from :func:`numpy_source`.
    name : str
        The function it defines.

    Returns
    -------
    callable

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> f = compile_source(numpy_source("f", expression_program([sp.cos(q[0])], q), 2, (1,)), "f")
    >>> f(np.array([0.0, 1.0])).tolist()
    [1.0]
    """
    namespace = {"numpy": np}
    exec(compile(source, f"<irb140 generated {name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]


# --- the compiled backend: the C printer (building and loading the library: irb140.native) ----------

BACKENDS = ("numpy", "c")


C_BLOCK = 64  # samples per block: checks and trigonometry first, then the arithmetic
C_HEADER = """#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* finiteness by the exponent bits: -ffast-math lets the compiler assume isfinite() is true */
static inline int finite_bits(double x) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return (bits & 0x7ff0000000000000ULL) != 0x7ff0000000000000ULL;
}
"""


def c_source(name: str, program: Program | TermProgram, n: int, shape: tuple[int, ...], vector: bool = True) -> str:
    """C source of ``long name(const double *q, ..., double *out, long count)`` for a program.

    Arrays are (joint, sample) in C order: element (j, k) of a batch of ``count`` samples is at
    ``j * count + k``; the outputs likewise, with their ``shape`` flattened in front. Samples go
    in blocks: one loop checks the inputs, one SIMD loop per cosine or sine (with -ffast-math,
    glibc's vector math library evaluates 4 or 8 at once), then one SIMD loop (no calls, no
    branches) does the arithmetic. Blocks are shared out over threads by OpenMP when the compiler
    has it. The function returns the number of samples with a NaN or infinite input, so that the
    caller can refuse them without a separate pass over the data. ``name_single(in, out)`` does
    one sample whose inputs lie one after the other in ``in``.

    Parameters
    ----------
    name : str
        The C function's name.
    program : Program
        The straight-line code (checked by :func:`check_symbols` first).
    n : int
        The number of joints.
    shape : tuple of int
        The shape of one sample's output ((n, n) for M, (n,) for a vector).
    vector : bool
        Vectorise the arithmetic loop (False: only the trigonometry; see :data:`VECTOR_OPERATIONS`).

    Returns
    -------
    str

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> source = c_source("f", expression_program([sp.cos(q[0])], q), 2, (1,))
    >>> source.splitlines()[0]
    'long f(const double *restrict q, double *restrict out, long count) {'
    """
    term_program = isinstance(program, TermProgram)
    if not term_program:
        check_symbols(program, n)
    printer = C99CodePrinter()
    arguments = ", ".join(f"const double *restrict {a}" for a in program.inputs)
    used = program.used if term_program else program.used_symbols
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
    lines += ["        #pragma omp simd"] if vector else []
    lines += ["        for (long b = 0; b < size; ++b) {", "            const long k = start + b;"]
    used_names = {str(symbol) for symbol in used}  # by name: the model's symbols are real=True ones
    for argument in program.inputs:
        for i in range(n):
            if f"{argument}{i + 1}" in used_names:
                lines.append(f"            const double {argument}{i + 1} = {argument}[{i} * count + k];")
    lines += [f"            const double {symbol} = {symbol}_[b];" for _, symbol, _ in trig]
    def printed(expr) -> str:  # a term program's text is already C
        return expr if term_program else printer.doprint(sp.sympify(expr).evalf(17))

    for symbol, expr in program.definitions:
        lines.append(f"            const double {symbol} = {printed(expr)};")
    for index, expr in enumerate(program.outputs):
        lines.append(f"            out[{index} * count + k] = {printed(expr)};")
    lines += ["        }", "    }", "    return bad;", "}", ""]
    pointers = ", ".join(f"in + {k * n}" for k in range(len(program.inputs)))
    lines += [f"long {name}_single(const double *restrict in, double *restrict out) {{",
              f"    return {name}({pointers}, out, 1);", "}", ""]
    return "\n".join(lines)


FLOAT64 = np.dtype(np.float64)
def accel_source(n: int) -> str:
    """C source of the compiled forward dynamics and RK4 step of an n-joint model, without and with drives.

    ``long accel_single(in, out)`` computes qdd = M(q)^-1 (tau - C(q, qd) qd - G(q)) for one
    state, with ``in`` = (q, qd, tau) one after the other. It uses the library's ``M_single``
    and, for C qd + G, ``tau_single`` with qdd = 0 (the RNEA's straight-line program, about a fifth of
    the operations of the model's C qd polynomial for the IRB 140), and solves by a Cholesky factorisation M = L L^T (M is
    symmetric positive definite for a physical arm); it returns the number of bad inputs, or -1
    when M(q) is not positive definite. ``rk4_single(in, h, out)`` is one Runge-Kutta step of
    ``h`` seconds with the torque held, from four such calls. ``accel_driven_single`` and
    ``rk4_driven_single`` do the same for the model with drives (:mod:`irb140.drives`):
    ``in`` continues with the drive parameters (N^2 I_m, F_v, F_c per joint, then v_s), and
    qdd = (M + diag(N^2 I_m))^-1 (tau - C qd - G - F_v qd - F_c tanh(qd / v_s)).

    Parameters
    ----------
    n : int
        The number of joints.

    Returns
    -------
    str
        C source, appended to the model's library before it is compiled.

    Examples
    --------
    >>> "long accel_single(const double *restrict in, double *restrict out)" in accel_source(2)
    True
    """
    return f"""
/* drive = NULL, or (N^2 I_m [n], F_v [n], F_c [n], v_s) */
static long accel_core(const double *restrict in, const double *restrict drive, double *restrict out) {{
    /* C qd + G by the RNEA program with qdd = 0: about a fifth of the operations of the model's C qd for the IRB 140 */
    double M[{n * n}], state[{3 * n}], bias[{n}], b[{n}];
    for (int i = 0; i < {2 * n}; ++i) state[i] = in[i];
    for (int i = {2 * n}; i < {3 * n}; ++i) state[i] = 0.0;
    long bad = M_single(in, M) + tau_single(state, bias);
    for (int i = {2 * n}; i < {3 * n}; ++i) bad += !finite_bits(in[i]);  /* tau: read by no program above */
    if (bad) return bad;
    for (int i = 0; i < {n}; ++i) b[i] = in[{2 * n} + i] - bias[i];
    if (drive) {{
        if (!(finite_bits(drive[{3 * n}]) && drive[{3 * n}] > 0.0)) return 1;
        for (int i = 0; i < {n}; ++i) {{
            const double qd = in[{n} + i];
            M[i * {n} + i] += drive[i];
            b[i] -= drive[{n} + i] * qd + drive[{2 * n} + i] * tanh(qd / drive[{3 * n}]);
        }}
    }}
    for (int j = 0; j < {n}; ++j) {{  /* L overwrites M's lower triangle */
        double d = M[j * {n} + j];
        for (int k = 0; k < j; ++k) d -= M[j * {n} + k] * M[j * {n} + k];
        if (!(d > 0.0)) return -1;
        d = sqrt(d);
        M[j * {n} + j] = d;
        for (int i = j + 1; i < {n}; ++i) {{
            double s = M[i * {n} + j];
            for (int k = 0; k < j; ++k) s -= M[i * {n} + k] * M[j * {n} + k];
            M[i * {n} + j] = s / d;
        }}
    }}
    for (int i = 0; i < {n}; ++i) {{  /* L y = b */
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= M[i * {n} + k] * b[k];
        b[i] = s / M[i * {n} + i];
    }}
    for (int i = {n - 1}; i >= 0; --i) {{  /* L^T x = y */
        double s = b[i];
        for (int k = i + 1; k < {n}; ++k) s -= M[k * {n} + i] * out[k];
        out[i] = s / M[i * {n} + i];
    }}
    for (int i = 0; i < {n}; ++i) if (!finite_bits(out[i])) return 1;  /* overflow: the checked route says so */
    return 0;
}}

/* one classical Runge-Kutta step of h seconds with the torque held (a zero-order hold):
   in = (q, qd, tau), out = (q, qd) after the step */
static long rk4_core(const double *restrict in, const double *restrict drive, double h, double *restrict out) {{
    double s[{3 * n}], a1[{n}], a2[{n}], a3[{n}], a4[{n}];
    const double *q = in, *qd = in + {n};
    long bad = accel_core(in, drive, a1);
    for (int i = 0; i < {n}; ++i) {{ s[i] = q[i] + 0.5 * h * qd[i]; s[{n} + i] = qd[i] + 0.5 * h * a1[i]; s[{2 * n} + i] = in[{2 * n} + i]; }}
    if (!bad) bad = accel_core(s, drive, a2);
    double qd2[{n}];
    for (int i = 0; i < {n}; ++i) qd2[i] = s[{n} + i];
    for (int i = 0; i < {n}; ++i) {{ s[i] = q[i] + 0.5 * h * qd2[i]; s[{n} + i] = qd[i] + 0.5 * h * a2[i]; }}
    if (!bad) bad = accel_core(s, drive, a3);
    double qd3[{n}];
    for (int i = 0; i < {n}; ++i) qd3[i] = s[{n} + i];
    for (int i = 0; i < {n}; ++i) {{ s[i] = q[i] + h * qd3[i]; s[{n} + i] = qd[i] + h * a3[i]; }}
    if (!bad) bad = accel_core(s, drive, a4);
    if (bad) return bad;
    for (int i = 0; i < {n}; ++i) {{
        out[i] = q[i] + h / 6.0 * (qd[i] + 2.0 * qd2[i] + 2.0 * qd3[i] + s[{n} + i]);
        out[{n} + i] = qd[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
    }}
    return 0;
}}

long accel_single(const double *restrict in, double *restrict out) {{ return accel_core(in, 0, out); }}
long rk4_single(const double *restrict in, double h, double *restrict out) {{ return rk4_core(in, 0, h, out); }}
long accel_driven_single(const double *restrict in, double *restrict out) {{ return accel_core(in, in + {3 * n}, out); }}
long rk4_driven_single(const double *restrict in, double h, double *restrict out) {{
    return rk4_core(in, in + {3 * n}, h, out);
}}
"""




ARGUMENTS = {"M": ("q",), "G": ("q",), "Cqd": ("q", "qd"), "tau": ("q", "qd", "qdd")}
CHUNK = 2048  # samples per NumPy evaluation of a large batch
SAY_COMPILING_ABOVE = 10_000  # operations: the IRB 140's 3,200 compile in a few seconds, a Panda's 19,000 in tens


@dataclass(frozen=True)
class NumericDynamics:
    """Numeric callables of a derived model; each takes arrays of shape (n,) or (n, N).

    ``M(q)`` -> (n, n[, N]); ``Cqd(q, qd)``, ``G(q)`` -> (n[, N]), evaluating the model's own
    expressions; ``tau(q, qd, qdd)`` -> (n[, N]), the RNEA's straight-line program (fast; checked
    against M qdd + Cqd + G by :func:`irb140.verify.check_model`); ``accel(q, qd, tau)`` the
    forward dynamics and ``C(q, qd)`` the Coriolis matrix.

    Parameters
    ----------
    dof : int
        The number of joints.
    functions : dict
        Name -> callable, as generated.
    sources : dict
        The code generated in this process (none when a cached library was found).
    operation_counts : dict
        The programs' sizes after CSE.
    backend : {"numpy", "c"}
        Which backend the functions use.
    model : DynamicsModel, optional
        The model they came from.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> numeric = derive(planar_2link()).numeric()
    >>> numeric.backend, numeric.G(np.zeros(2)).round(3).tolist()
    ('numpy', [19.62, 4.905])
    """

    dof: int
    functions: dict
    sources: dict
    operation_counts: dict
    backend: str = "numpy"
    model: Any = field(default=None, repr=False, compare=False)  # for what is generated on first use (C)
    single: dict = field(default_factory=dict, repr=False, compare=False)  # name -> fast one-state caller

    def _call(self, name: str, *arrays):
        if self.backend == "c":  # float64 arrays of one shape go straight in (the C code checks NaN and inf)
            first = arrays[0]
            if (type(first) is np.ndarray and first.dtype is FLOAT64 and 0 < first.ndim < 3 and first.shape[0] == self.dof
                    and all(type(a) is np.ndarray and a.dtype is FLOAT64 and a.shape == first.shape for a in arrays[1:])):
                out = self.functions[name](*arrays)
                if out is not None:
                    return out
        names = ARGUMENTS[name]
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
        single = self.single.get("M")  # one state, C backend: no Python between here and C
        if single is not None and (out := single(q)) is not None:
            return out
        return self._call("M", q)

    def Cqd(self, q, qd):
        """The Coriolis and centrifugal torques C(q, qd) qd."""
        single = self.single.get("Cqd")  # one state, C backend: no Python between here and C
        if single is not None and (out := single(q, qd)) is not None:
            return out
        return self._call("Cqd", q, qd)

    def G(self, q):
        """The gravity torques G(q)."""
        single = self.single.get("G")  # one state, C backend: no Python between here and C
        if single is not None and (out := single(q)) is not None:
            return out
        return self._call("G", q)

    def tau(self, q, qd, qdd):
        """Inverse dynamics tau = M qdd + C qd + G, by the RNEA's straight-line program."""
        single = self.single.get("tau")  # one state, C backend: no Python between here and C
        if single is not None and (out := single(q, qd, qdd)) is not None:
            return out
        return self._call("tau", q, qd, qdd)

    def accel(self, q, qd, tau):
        """Forward dynamics of one state, qdd = M(q)^-1 (tau - C(q, qd) qd - G(q)), (n,): with the
        C backend one compiled call (M, C qd, G and a Cholesky solve); else NumPy's solve."""
        single = self.single.get("accel")
        if single is not None and (out := single(q, qd, tau)) is not None:
            return out
        function = self.functions.get("accel")
        if function is not None:
            args = [q, qd, tau]
            if all(type(a) is np.ndarray and a.dtype is FLOAT64 and a.shape == (self.dof,) for a in args):
                out = function(*args)
                if out is not None:
                    return out
        q, qd, tau = (check_joint_array(a, self.dof, label) for a, label in ((q, "q"), (qd, "qd"), (tau, "tau")))
        if not (q.shape == qd.shape == tau.shape == (self.dof,)):
            raise ValueError(f"q, qd, tau: one state each, shape ({self.dof},); got {q.shape}, {qd.shape}, {tau.shape}")
        return solve_accel(self.M(q), tau - self.Cqd(q, qd) - self.G(q), q)

    def rk4_step(self, q, qd, tau, step: float):
        """One classical Runge-Kutta step of ``step`` seconds from (q, qd) with ``tau`` held over it:
        the new (q, qd). One compiled call with the C backend (four forward dynamics); None where
        the backend has none, or the state or M(q) is bad (the caller then takes the NumPy route,
        which says what is wrong)."""
        single = self.single.get("rk4")
        out = single(q, qd, tau, step) if single is not None else None
        if out is not None:
            return out[:self.dof], out[self.dof:]
        function = self.functions.get("rk4")
        if function is None:
            return None
        out = function(q, qd, tau, float(step))
        return None if out is None else (out[:self.dof], out[self.dof:])

    def C(self, q, qd):
        """The Coriolis matrix C(q, qd), (n, n[, N]), with C qd = Cqd and dM/dt - 2C skew-symmetric
        (:meth:`irb140.dynamics_model.DynamicsModel.coriolis_matrix`; beyond the paper). NumPy
        code generated from the canonical terms on the first call, whatever the backend."""
        if "C" not in self.functions:
            if self.model is None:
                raise ValueError("C: these functions were made without their model; use model.numeric()")
            trig, matrix = self.model.coriolis_ring()
            n = self.dof
            program = polynomial_program(trig, [matrix[i][j] for i in range(n) for j in range(n)], inputs=("q", "qd"))
            self.sources["C"] = numpy_source("C", program, n, (n, n))
            self.operation_counts["C"] = program.operation_count
            self.functions["C"] = compile_source(self.sources["C"], "C")
        q, qd = check_joint_array(q, self.dof, "q"), check_joint_array(qd, self.dof, "qd")
        if q.shape != qd.shape:
            raise ValueError(f"q, qd: shapes differ ({q.shape}, {qd.shape}); give equal shapes")
        return self.functions["C"](q, qd)


def _canonical_entries(model) -> dict:
    """name -> (the canonical polynomials of its outputs in order, inputs, output shape) for M, G, C qd."""
    n, poly = model.dof, model.polynomials
    return {"M": ([poly["M", max(i, j), min(i, j)] for i in range(n) for j in range(n)], ("q",), (n, n)),
            "G": ([poly["G", i] for i in range(n)], ("q",), (n,)),
            "Cqd": ([poly["Cqd", i] for i in range(n)], ("q", "qd"), (n,))}


def model_programs(model) -> dict:
    """name -> (Program, output shape) of M, G, C qd (from the canonical terms when the model has
    them, else from its expressions) and tau (the RNEA's straight-line program)."""
    n = model.dof
    if model.polynomials is not None:  # canonical: from the terms themselves
        trig = model.robot.ring()
        programs = {name: (polynomial_program(trig, polynomials, inputs=inputs), shape)
                    for name, (polynomials, inputs, shape) in _canonical_entries(model).items()}
    else:
        programs = {
            "M": (expression_program([model.M[i, j] for i in range(n) for j in range(n)], model.q), (n, n)),
            "G": (expression_program(list(model.G), model.q), (n,)),
            "Cqd": (expression_program(list(model.Cqd), model.q, inputs=("q", "qd")), (n,)),
        }
    programs["tau"] = (rnea_program(model.robot), (n,))
    return programs


O3_TERMS = 5_000  # a canonical model of at most this many terms is compiled at -O3 (see irb140.native.C_FLAGS):
# the IRB 140 (1,590 terms), the UR5 and the KUKA iiwa (4,150); a 7-joint Panda (19,699) at -O2


def _optimisation(model) -> tuple[str, ...]:
    """The compiler option that overrides -O2 for a small model's library, or none."""
    if model.polynomials is not None and sum(len(p) for p in model.polynomials.values()) <= O3_TERMS:
        return ("-O3",)
    return ()


PART_OPERATIONS = 3_000  # per C function at most: gcc's register allocation grows faster than a function's length
# (an 8-joint Panda's C qd of 47,829 operations in one function: 65 s of one core; in parts of 3,000, about 1 s each)
VECTOR_OPERATIONS = 10_000  # a function's arithmetic is vectorised (SIMD over samples) up to this many operations:
# beyond, gcc's vectoriser on thousands of lines costs compile time for nothing measurable (an 8-joint Panda's
# C qd vectorised: its whole library in 19.0 s instead of 13.3 s, 0.33 M samples/s either way); the
# trigonometry stays vectorised
KEEP_BYTES = 256 * 1024  # the block's values passed between parts, per thread: the block shrinks to stay in a cache
_OPERATOR = re.compile(r"(?<![eE])[-+*]")  # not an exponent's sign


def _cut(program: TermProgram) -> list[tuple[int, int]]:
    """Consecutive ranges of the definitions, each under :data:`PART_OPERATIONS` operations."""
    ranges, begin, size = [], 0, 0
    for k, (_, text) in enumerate(program.definitions):
        cost = max(1, len(_OPERATOR.findall(text)))
        if size and size + cost > PART_OPERATIONS:
            ranges.append((begin, k))
            begin, size = k, 0
        size += cost
    ranges.append((begin, len(program.definitions)))
    return ranges


def c_parts(name: str, program: TermProgram, n: int, vector: bool = True) -> tuple[str, list[str]]:
    """A program too long for one C function (:data:`PART_OPERATIONS`) as consecutive parts of its
    own straight-line code, each a function in its own translation unit (compiled side by side),
    and the function ``name`` that calls them in turn on each block of samples. A value one part
    defines and a later one reads passes through an array of the block's values (each thread's on
    the heap; one state's on the stack when it fits in 64 kB), so the parts
    together do exactly the program's operations: nothing is recomputed, no sharing is lost.

    Parameters
    ----------
    name, program, n, vector
        As for :func:`c_source` (the outputs are written in the program's order, flattened).

    Returns
    -------
    (str, list of str)
        The calling function (with ``name_single``) and the parts' units.

    Examples
    --------
    >>> q = sp.symbols("q1 q2")
    >>> main, parts = c_parts("f", expression_program([sp.cos(q[0])], q), 2)
    Traceback (most recent call last):
    ...
    TypeError: c_parts takes a TermProgram (canonical terms or the RNEA's tape)
    """
    if not isinstance(program, TermProgram):
        raise TypeError("c_parts takes a TermProgram (canonical terms or the RNEA's tape)")
    ranges = _cut(program)
    defined_in = {symbol: part for part, (begin, end) in enumerate(ranges)
                  for symbol, _ in program.definitions[begin:end]}
    reads = [set() for _ in ranges]  # the names each part reads
    for part, (begin, end) in enumerate(ranges):
        for _, text in program.definitions[begin:end]:
            reads[part].update(_IDENTIFIER.findall(text))
    for text in program.outputs:  # the outputs are written by the last part
        reads[-1].update(_IDENTIFIER.findall(text))
    kept = sorted({symbol for part, names in enumerate(reads) for symbol in names
                   if defined_in.get(symbol, part) < part}, key=lambda symbol: (defined_in[symbol], symbol))
    slot = {symbol: k for k, symbol in enumerate(kept)}
    block = C_BLOCK
    while block > 1 and len(kept) * block * 8 > KEEP_BYTES:
        block //= 2
    trig = [(i, symbol, function) for i, (c, s) in enumerate(program.trig)
            for symbol, function in ((c, "cos"), (s, "sin")) if symbol in program.used]
    trig_slot = {symbol: k for k, (_, symbol, _) in enumerate(trig)}
    arguments = ", ".join(f"const double *restrict {a}" for a in program.inputs)
    signature = (f"({arguments}, const double *restrict trig, double *restrict keep, double *restrict out, long start, "
                 "long size, long count, long stride)")
    inputs = {f"{argument}{i + 1}": (argument, i) for argument in program.inputs for i in range(n)}
    units = []
    for part, (begin, end) in enumerate(ranges):
        lines = [f"void {name}__part{part}{signature} {{"] + (["    #pragma omp simd"] if vector else []) + [
                 "    for (long b = 0; b < size; ++b) {", "        const long k = start + b;"]
        for symbol in sorted(reads[part] & inputs.keys()):
            argument, i = inputs[symbol]
            lines.append(f"        const double {symbol} = {argument}[{i} * count + k];")
        lines += [f"        const double {symbol} = trig[{trig_slot[symbol]} * stride + b];"
                  for symbol in sorted(reads[part] & trig_slot.keys())]
        # an earlier part's value is read where it is used and a value for a later part stored where it is
        # defined: a thousand locals loaded at the top would all be live at once (register allocation)
        earlier = {symbol: f"keep[{slot[symbol]} * stride + b]" for symbol in reads[part]
                   if symbol in slot and defined_in[symbol] < part}
        def read(text: str) -> str:
            return _IDENTIFIER.sub(lambda match: earlier.get(match.group(0), match.group(0)), text)
        for symbol, text in program.definitions[begin:end]:
            lines.append(f"        const double {symbol} = {read(text)};")
            if symbol in slot:
                lines.append(f"        keep[{slot[symbol]} * stride + b] = {symbol};")
        if part == len(ranges) - 1:
            lines += [f"        out[{index} * count + k] = {read(text)};" for index, text in enumerate(program.outputs)]
        lines += ["    }", "}", ""]
        units.append(C_HEADER + "\n".join(lines))
    finite = " && ".join(f"finite_bits({argument}[{i} * count + k])" for argument in program.inputs for i in range(n))
    passed = ", ".join(program.inputs)
    slots, trig_slots = max(1, len(kept)), max(1, len(trig))
    # one state (the _single calls): its values on the caller's stack when they fit in 64 kB, else on the heap;
    # a batch: each thread's block of values on the heap (an OpenMP thread's stack may be 128 kB or less)
    one = ([f"        double keep[{slots}];"] if slots <= 8192 else
           [f"        double *keep = malloc(sizeof(double) * {slots});", f"        if (keep == NULL) return {NO_MEMORY};"])
    one += [f"        double trig[{trig_slots}];", "        const long k = 0, start = 0, size = 1;",
            f"        const long bad = !({finite});"]
    one += [f"        trig[{k}] = {function}(q[{i}]);" for k, (i, symbol, function) in enumerate(trig)]
    one += [f"        {name}__part{part}({passed}, trig, keep, out, start, size, count, 1);" for part in range(len(ranges))]
    one += (["        free(keep);"] if slots > 8192 else []) + ["        (void)k;", "        return bad;"]
    main = [f"void {name}__part{part}{signature};" for part in range(len(ranges))] + [
        f"long {name}({arguments}, double *restrict out, long count) {{",
        "    if (count == 1) {", *one, "    }",
        "    long bad = 0, failed = 0;",
        "    #pragma omp parallel reduction(+:bad) reduction(|:failed) if(count > 4096)",
        "    {",
        f"        double *keep = malloc(sizeof(double) * {slots * block});",
        f"        double trig[{trig_slots * block}];",
        "        failed |= keep == NULL;",
        "        #pragma omp for schedule(static)",
        f"        for (long start = 0; start < count; start += {block}) {{",
        "            if (keep == NULL) continue;",
        f"            const long size = count - start < {block} ? count - start : {block};",
        "            for (long b = 0; b < size; ++b) {", "                const long k = start + b;",
        f"                bad += !({finite});", "            }"]
    for k, (i, symbol, function) in enumerate(trig):
        main += ["            #pragma omp simd", "            for (long b = 0; b < size; ++b)",
                 f"                trig[{k} * {block} + b] = {function}(q[{i} * count + start + b]);"]
    main += [f"            {name}__part{part}({passed}, trig, keep, out, start, size, count, {block});"
             for part in range(len(ranges))]
    pointers = ", ".join(f"in + {k * n}" for k in range(len(program.inputs)))
    main += ["        }", "        free(keep);", "    }", f"    return failed ? {NO_MEMORY} : bad;  /* no memory for the values */", "}", "",
             f"long {name}_single(const double *restrict in, double *restrict out) {{",
             f"    return {name}({pointers}, out, 1);", "}", ""]
    return "\n".join(main), units


def c_units(model) -> tuple[list[str], dict]:
    """The C translation units of a model's compiled backend, and the operations per function.

    M, G, C qd and tau (the RNEA) each become one function or, beyond :data:`PART_OPERATIONS`,
    consecutive parts of their code in units of their own (:func:`c_parts`, compiled in parallel
    by :func:`irb140.native.compile_library`); then forward dynamics and RK4.

    Parameters
    ----------
    model : DynamicsModel
        A derived numeric model.

    Returns
    -------
    (list of str, dict)
        The units (the first holds the named functions) and name -> operations.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> units, counts = c_units(derive(planar_2link()))
    >>> len(units), sorted(counts)
    (1, ['Cqd', 'G', 'M', 'tau'])
    """
    n = model.dof
    main, units, counts = [C_HEADER], [], {}
    for name, (program, shape) in model_programs(model).items():
        counts[name] = program.operation_count
        vector = program.operation_count <= VECTOR_OPERATIONS
        if isinstance(program, TermProgram) and program.operation_count > PART_OPERATIONS:
            caller, parts = c_parts(name, program, n, vector)
            main.append(caller)
            units += parts
        else:
            main.append(c_source(name, program, n, shape, vector=vector))
    main += [accel_source(n), _counts_source(counts)]
    return ["\n".join(main)] + units, counts


# the generator's code as this process loaded it: a file edited on disk while a kernel runs must not
# give the old code's library the new code's name (read once, at import)
_GENERATOR_DIGEST = hashlib.sha256(b"".join(Path(__file__).with_name(name).read_bytes() for name in (
    "codegen.py", "native.py", "horner.py", "tape.py", "rnea.py", "kinematics.py"))).hexdigest()


def model_fingerprint(model) -> str:
    """What a model's compiled library is, without generating it: a hash of the generator's own
    code (this module, :mod:`irb140.horner`, :mod:`irb140.tape`, the RNEA it records and
    :mod:`irb140.native`), the robot (every parameter), the level and the
    model's terms (or expressions). Two models with one fingerprint give the same C source."""
    digest = hashlib.sha256()
    digest.update(_GENERATOR_DIGEST.encode())
    digest.update(model.robot.key().encode())
    digest.update(model.simplify.encode())
    if model.polynomials is not None:
        trig = model.robot.ring()
        for key in model_entries(model.dof):
            digest.update(repr((key, trig.to_terms(model.polynomials[key]))).encode())
    else:
        for matrix in (model.M, model.Cqd, model.G):
            digest.update(sp.srepr(matrix).encode())
    return "model:" + digest.hexdigest()


def _counts_source(counts: dict) -> str:
    """The operation counts, kept in the library so that a cached one can report them."""
    text = json.dumps(counts, sort_keys=True).replace('"', '\\"')
    return f'\nconst char *irb140_counts(void) {{ return "{text}"; }}\n'


def _library_counts(library) -> dict:
    function = library.irb140_counts
    function.argtypes, function.restype = [], ctypes.c_char_p
    return json.loads(function().decode())


def numeric_dynamics(model, backend: str = "numpy") -> NumericDynamics:
    """The numeric functions of a derived model: M, Cqd and G from the model's own expressions, tau
    from the RNEA's straight-line program (the numerical phase of Algorithm 1).

    ``backend="numpy"`` (always available) evaluates the generated expressions on arrays;
    ``backend="c"`` compiles the same expressions as C (cached after the first build, OpenMP when
    the compiler has it). Without a working C compiler it says so once (a warning) and falls back
    to NumPy. Most callers use :meth:`DynamicsModel.numeric`, which keeps the result.

    Parameters
    ----------
    model : DynamicsModel
        A derived model.
    backend : {"numpy", "c"}
        How to evaluate.

    Returns
    -------
    NumericDynamics
        Its ``backend`` tells which one is in use.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> numeric_dynamics(derive(planar_2link())).M(np.zeros(2)).round(3).tolist()
    [[2.7, 0.85], [0.85, 0.35]]
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend: {backend!r} is not available; use one of {BACKENDS}")
    if model.robot.is_symbolic:
        raise ValueError(f"robot {model.robot.name!r} has symbolic parameters; numeric functions need numbers: "
                         "substitute them first (DynamicsModel.subs)")
    n = model.dof
    if backend == "c":
        counts: dict = {}
        generated: dict = {}

        def source() -> list[str]:  # called only when the library is not in the cache yet
            units, operations = c_units(model)
            counts.update(operations)
            if sum(counts.values()) > SAY_COMPILING_ABOVE:  # a compile of many seconds says what it is doing
                print(f"irb140: compiling the C backend of {model.robot.name} ({sum(counts.values()):,} operations), "
                      "once: the library is cached", file=sys.stderr, flush=True)
            generated["c"] = "\n".join(units)
            return units
        try:
            library = compile_library(source, key=model_fingerprint(model), flags=_optimisation(model))  # checked
        except CompilerMissing as error:
            warnings.warn(f"compiled backend unavailable ({error}); using the numpy backend", stacklevel=2)
        else:
            shapes = {"M": (n, n), "G": (n,), "Cqd": (n,), "tau": (n,)}
            functions = {name: load_compiled(library, name, len(ARGUMENTS[name]), n, shape)
                         for name, shape in shapes.items()}
            functions["accel"] = load_single(library, "accel", 3, n, (n,))
            functions["rk4"] = load_single(library, "rk4", 3, n, (2 * n,), scalars=1)
            functions["accel_driven"] = load_single(library, "accel_driven", 3, n, (n,), extra=3 * n + 1)
            functions["rk4_driven"] = load_single(library, "rk4_driven", 3, n, (2 * n,), scalars=1, extra=3 * n + 1)
            drive = (n, n, n, 3 * n + 1)
            single = {name: single_call(library, name, (n,) * len(ARGUMENTS[name]), shape) for name, shape in shapes.items()}
            single.update(accel=single_call(library, "accel", (n, n, n), (n,)),
                          rk4=single_call(library, "rk4", (n, n, n), (2 * n,), step=True),
                          accel_driven=single_call(library, "accel_driven", drive, (n,)),
                          rk4_driven=single_call(library, "rk4_driven", drive, (2 * n,), step=True))
            return NumericDynamics(n, functions, generated, counts or _library_counts(library), "c", model,
                                   {name: call for name, call in single.items() if call is not None})
    programs = model_programs(model)
    counts = {name: program.operation_count for name, (program, _) in programs.items()}
    sources = {name: numpy_source(name, program, n, shape) for name, (program, shape) in programs.items()}
    functions = {name: compile_source(source, name) for name, source in sources.items()}
    return NumericDynamics(n, functions, sources, counts, "numpy", model)

__all__ = [
    "accel_source", "ARGUMENTS", "BACKENDS", "C_BLOCK", "C_HEADER", "c_parts", "c_source", "c_units", "check_symbols", "CHUNK", "compile_source",
    "expression_program", "numeric_dynamics", "NumericDynamics", "numpy_source", "polynomial_program", "Program",
    "rnea_program",
    "SUM_CHUNK",
]
