"""The trigonometric polynomial ring of a revolute chain, and the sum-of-angles normal form.

A revolute chain's dynamics is a polynomial in c_i = cos q_i, s_i = sin q_i, the rates qd_i, qdd_i
(and, for symbolic robots, the parameters) with rational coefficients. With s_i^2 replaced by
1 - c_i^2 until every s_i has degree at most 1, that polynomial is unique: two derivations are
equal exactly when their canonical polynomials are identical. The arithmetic is python-flint's
``fmpq_mpoly`` (FLINT's sparse multivariate polynomials over Q, written in C), in lex order with
the sines first, so that the remainder of a division by s_i^2 + c_i^2 - 1 is that canonical form.

The same polynomial has a second unique form, the one textbooks print: for each monomial of the
rates, a sum of A cos(k.q) + B sin(k.q) over integer vectors k (a cos q2 + b cos(q2 + q3) ...).
:func:`sum_of_angles` computes it directly by product-to-sum, with no simplifier.

This module is algebra only: the RNEA that runs in the ring lives in :mod:`irb140.rnea`.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Sequence

import flint
import sympy as sp

from .symbols import joint_symbols

Poly = flint.fmpq_mpoly


class TrigRing:
    """The ring Q[c_1..c_n, s_1..s_n, qd_1..qd_n, qdd_1..qdd_n (, parameters)] with s_i^2 = 1 - c_i^2.

    Elements are ``flint.fmpq_mpoly``; :meth:`reduce` brings one to the canonical form (no s_i
    squared), unique for each function, which is why canonical models compare exactly. Elements
    travel (between processes, into files) as plain terms, :meth:`to_terms`: (exponents,
    numerator, denominator) in FLINT's (lex, deterministic) order, the exponents in the order of
    the generators s_1..s_n, c_1..c_n, qd_1..qd_n, qdd_1..qdd_n, parameters.

    A prismatic joint's position q_i is itself a generator x_i (after the parameters, one per
    prismatic joint, no relation): its c_i, s_i are generators that never appear. A ring of
    revolute joints has exactly the generators it always had.

    Parameters
    ----------
    n : int
        The number of joints.
    parameters : sequence of sympy.Symbol
        Symbolic robot parameters, as extra generators (none for a numeric robot).
    prismatic : sequence of int
        The (0-based) indices of the prismatic joints.

    Examples
    --------
    >>> ring = TrigRing(1)
    >>> q, qd, qdd = sp.symbols("q1 qd1 qdd1", real=True)
    >>> ring.to_expr(ring.reduce(ring.s[0] ** 2 + ring.c[0] ** 2), (q,), (qd,), (qdd,))
    1
    """

    def __init__(self, n: int, parameters: Sequence[sp.Symbol] = (), prismatic: Sequence[int] = ()):
        self.n = n
        self.parameters = tuple(parameters)
        self.prismatic = tuple(sorted(set(int(i) for i in prismatic)))
        if any(not 0 <= i < n for i in self.prismatic):
            raise ValueError(f"prismatic: joint indices {self.prismatic} are not all in 0..{n - 1}")
        names = ([f"s{i}" for i in range(1, n + 1)] + [f"c{i}" for i in range(1, n + 1)]
                 + [f"qd{i}" for i in range(1, n + 1)] + [f"qdd{i}" for i in range(1, n + 1)]
                 + [f"p{k}" for k in range(len(self.parameters))] + [f"x{i + 1}" for i in self.prismatic])
        self.context = flint.fmpq_mpoly_ctx.get(tuple(names), "lex")
        gens = self.context.gens()
        self.s, self.c = list(gens[:n]), list(gens[n:2 * n])
        self.qd, self.qdd = list(gens[2 * n:3 * n]), list(gens[3 * n:4 * n])
        first = 4 * n + len(self.parameters)
        self._position_index = {joint: first + k for k, joint in enumerate(self.prismatic)}
        self.x = [gens[self._position_index[i]] if i in self._position_index else None for i in range(n)]
        self.generators = len(gens)
        self.zero = self.context.from_dict({})
        self.symbols = joint_symbols(n)  # (q, qd, qdd): what to_expr and from_expr write and read by default
        self._circles = [s**2 + c**2 - 1 for s, c in zip(self.s, self.c)]

    # --- building elements ---------------------------------------------------------------------------
    def lift(self, value) -> Poly:
        """A ring element from an int or a ring element (the RNEA mixes both)."""
        return value if isinstance(value, Poly) else self.context.constant(value)

    def constant(self, value: sp.Expr) -> Poly:
        """An exact SymPy value (a rational, or a polynomial in the parameter symbols) in the ring."""
        value = sp.expand(value)
        if not value.free_symbols:
            if not value.is_Rational:
                raise ValueError(
                    f"the canonical form needs rational constants, got {value}; twists and joint "
                    "offsets must be multiples of pi/2 (use simplify='none' for other values)")
            return self.context.constant(flint.fmpq(int(value.p), int(value.q)))
        unknown = value.free_symbols - set(self.parameters)
        if unknown:
            raise ValueError(f"parameter symbols {sorted(map(str, unknown))} are not in the ring")
        offset, terms = 4 * self.n, {}
        for monomial, coefficient in sp.Poly(value, *self.parameters).terms():
            if not coefficient.is_Rational:
                raise ValueError(f"the canonical form needs rational coefficients, got {coefficient}")
            terms[tuple([0] * offset + list(monomial) + [0] * len(self.prismatic))] = flint.fmpq(
                int(coefficient.p), int(coefficient.q))
        return self.context.from_dict(terms)

    def reduce(self, poly) -> Poly:
        """The canonical form: the remainder of a division by each s_i^2 + c_i^2 - 1 (every
        s_i^(2k+r) becomes s_i^r (1 - c_i^2)^k)."""
        poly = self.lift(poly)
        degrees = poly.degrees()
        for i, circle in enumerate(self._circles):
            if degrees[i] >= 2:
                poly = divmod(poly, circle)[1]
        return poly

    # --- plain terms ---------------------------------------------------------------------------------
    def terms(self, poly: Poly) -> Iterable[tuple[tuple[int, ...], Fraction]]:
        """(exponents, coefficient) of each term."""
        for exponents, coefficient in zip(poly.monoms(), poly.coeffs()):
            yield tuple(map(int, exponents)), Fraction(int(coefficient.numer()), int(coefficient.denom()))

    def to_terms(self, poly: Poly) -> list[tuple[tuple[int, ...], int, int]]:
        """Plain (exponents, numerator, denominator) triples in FLINT's order: picklable and JSON-able."""
        return [(tuple(map(int, exponents)), int(c.numer()), int(c.denom()))
                for exponents, c in zip(poly.monoms(), poly.coeffs())]

    def from_terms(self, terms: Iterable[Sequence]) -> Poly:
        """Inverse of :meth:`to_terms`."""
        return self.context.from_dict({tuple(m): flint.fmpq(int(num), int(den)) for m, num, den in terms})

    # --- SymPy expressions ---------------------------------------------------------------------------
    def expr_symbols(self, q=None, qd=None, qdd=None) -> list[sp.Expr]:
        """What each exponent stands for: sin q_i, cos q_i, qd_i, qdd_i, the parameters, then the
        prismatic joints' q_i (the joint symbols default to the package's,
        :func:`irb140.symbols.joint_symbols`)."""
        q, qd, qdd = (given if given is not None else default for given, default in zip((q, qd, qdd), self.symbols))
        return ([sp.sin(x) for x in q] + [sp.cos(x) for x in q] + list(qd) + list(qdd) + list(self.parameters)
                + [q[i] for i in self.prismatic])

    def to_expr(self, poly: Poly, q=None, qd=None, qdd=None) -> sp.Expr:
        """The expanded SymPy expression of a ring element, in cos q_i, sin q_i, qd_i, qdd_i."""
        return self.expression(poly, self.expr_symbols(q, qd, qdd))

    def expression(self, poly: Poly, symbols: Sequence[sp.Expr]) -> sp.Expr:
        """The expanded SymPy expression of a ring element with ``symbols[k]`` for generator k
        (code generation passes plain symbols c_i, s_i, so no cos/sin is built and rewritten)."""
        return sp.Add(*[sp.Mul(sp.Rational(c.numerator, c.denominator),
                               *[x if e == 1 else x**e for x, e in zip(symbols, exponents) if e])
                        for exponents, c in self.terms(poly)])

    def from_expr(self, expr: sp.Expr, q=None, qd=None, qdd=None) -> Poly:
        """A SymPy expression in sin/cos of the joints (sums of angles allowed) back into the ring."""
        gens = [sp.Dummy(f"g{k}") for k in range(self.generators)]
        mapping = dict(zip(self.expr_symbols(q, qd, qdd), gens))
        expanded = sp.expand(sp.expand_trig(sp.sympify(expr))).xreplace(mapping)
        leftover = expanded.free_symbols - set(gens)
        if leftover or expanded.has(sp.cos, sp.sin):
            raise ValueError(f"not a polynomial in cos/sin of the joints: {sorted(map(str, leftover))}")
        if expanded == 0:
            return self.zero
        terms = [(monomial, int(c.p), int(c.q)) for monomial, c in sp.Poly(expanded, *gens).terms()]
        return self.reduce(self.from_terms(terms))

    def operation_count(self, poly: Poly) -> int:
        """``sympy.count_ops`` of :meth:`to_expr`'s expression, counted from the terms alone.

        Each term c x1^e1 ... costs a multiplication per factor after the first (the integer
        numerator of c counts as a factor), a division when c is not an integer, a power per
        exponent above 1 and a sin or cos per trigonometric factor; the sum costs one addition or
        subtraction per term after the first, and a negation if every term is negative.
        """
        trig_generators = 2 * self.n
        total = negative = count = 0
        for exponents, coefficient in zip(poly.monoms(), poly.coeffs()):
            numerator, denominator = int(coefficient.numer()), int(coefficient.denom())
            count += 1
            negative += numerator < 0
            factors = sum(1 for e in exponents if e)
            total += (denominator != 1) + max(factors + (abs(numerator) != 1) - 1, 0)
            total += sum(1 for e in exponents if e > 1)
            total += sum(1 for e in exponents[:trig_generators] if e)
        if count == 0:
            return 0
        return total + count - 1 + (negative == count)

    # --- calculus ------------------------------------------------------------------------------------
    def diff_q(self, poly: Poly, k: int) -> Poly:
        """d/dq_k, using dc_k/dq_k = -s_k and ds_k/dq_k = c_k (a prismatic joint: d/dx_k)."""
        if k in self._position_index:
            return poly.derivative(self._position_index[k])
        return self.reduce(-self.s[k] * poly.derivative(self.n + k) + self.c[k] * poly.derivative(k))

    def derivative(self, poly: Poly, index: int) -> Poly:
        """The partial derivative by the generator at ``index`` (the order of :meth:`to_terms`)."""
        return poly.derivative(index)


# --- the sum-of-angles normal form -----------------------------------------------------------------

def angle_expansion(cosines: Sequence[int], sines: Sequence[int]) -> dict[tuple[int, ...], tuple[Fraction, Fraction]]:
    """A product of powers of cosines and sines as a sum of cosines and sines of sums of angles.

    prod cos(q_i)^a_i sin(q_i)^b_i = sum_k A_k cos(k.q) + B_k sin(k.q). Product to sum through the
    exponential form, cos x = (e^ix + e^-ix)/2 and sin x = (e^ix - e^-ix)/(2i): the product is a
    sum of C_k e^(i k.q) with C_-k the conjugate of C_k, so each pair is
    2 Re C_k cos(k.q) - 2 Im C_k sin(k.q).

    Parameters
    ----------
    cosines : sequence of int
        The powers a_i.
    sines : sequence of int
        The powers b_i.

    Returns
    -------
    dict
        {k: (A_k, B_k)} with the first non-zero entry of every k positive (k = 0: the constant).

    Examples
    --------
    >>> angle_expansion((1, 1), (0, 0))  # cos q1 cos q2 = cos(q1 - q2)/2 + cos(q1 + q2)/2
    {(1, -1): (Fraction(1, 2), Fraction(0, 1)), (1, 1): (Fraction(1, 2), Fraction(0, 1))}
    """
    n = len(cosines)
    waves = {(0,) * n: (Fraction(1), Fraction(0))}  # k -> (Re, Im) of the coefficient of e^(i k.q)
    for i in range(n):
        for sine, times in ((False, cosines[i]), (True, sines[i])):
            for _ in range(times):
                product: dict = {}
                for k, (re, im) in waves.items():
                    up, down = list(k), list(k)
                    up[i] += 1
                    down[i] -= 1
                    if sine:  # (re + i im)(-i/2) at k + e_i and (re + i im)(i/2) at k - e_i
                        parts = ((tuple(up), im / 2, -re / 2), (tuple(down), -im / 2, re / 2))
                    else:
                        parts = ((tuple(up), re / 2, im / 2), (tuple(down), re / 2, im / 2))
                    for key, r, m in parts:
                        a, b = product.get(key, (0, 0))
                        product[key] = (a + r, b + m)
                waves = {k: v for k, v in product.items() if v != (0, 0)}
    result = {}
    for k, (re, im) in sorted(waves.items()):
        lead = next((x for x in k if x), 0)
        if lead > 0:
            result[k] = (2 * re, -2 * im)
        elif lead == 0:
            result[k] = (re, Fraction(0))
    return result


def sum_of_angles(trig: TrigRing, poly: Poly, q, qd, qdd) -> sp.Expr:
    """The sum-of-angles normal form of a ring element, as a SymPy expression.

    Grouped by the monomials of the rates and parameters, each factor is a sum of
    A cos(k.q) + B sin(k.q) with rational A, B and integer vectors k whose first non-zero entry is
    positive: unique, so equal models give identical expressions (the "readable" level).

    Parameters
    ----------
    trig : TrigRing
        The ring.
    poly : flint.fmpq_mpoly
        A reduced element of it.
    q, qd, qdd : sequences of sympy.Symbol
        The joint symbols to write it in.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> ring = TrigRing(2)
    >>> q, qd, qdd = sp.symbols("q1:3", real=True), sp.symbols("qd1:3", real=True), sp.symbols("qdd1:3", real=True)
    >>> sum_of_angles(ring, ring.c[0] * ring.c[1] - ring.s[0] * ring.s[1], q, qd, qdd)
    cos(q1 + q2)
    """
    n = trig.n
    expansions: dict = {}
    grouped: dict = {}  # (rate exponents, k) -> [A, B]
    for exponents, coefficient in trig.terms(poly):
        trig_part = (exponents[n:2 * n], exponents[:n])  # (cosines, sines)
        if trig_part not in expansions:
            expansions[trig_part] = angle_expansion(*trig_part)
        rates = exponents[2 * n:]
        for k, (a, b) in expansions[trig_part].items():
            entry = grouped.setdefault((rates, k), [Fraction(0), Fraction(0)])
            entry[0] += coefficient * a
            entry[1] += coefficient * b
    rate_symbols = list(qd) + list(qdd) + list(trig.parameters) + [q[i] for i in trig.prismatic]
    total = []
    for (rates, k), (a, b) in sorted(grouped.items()):
        factor = sp.Mul(*[x**e for x, e in zip(rate_symbols, rates) if e])
        angle = sp.Add(*[m * x for m, x in zip(k, q) if m])
        if a:
            total.append(sp.Rational(a.numerator, a.denominator) * (sp.cos(angle) if any(k) else 1) * factor)
        if b:
            total.append(sp.Rational(b.numerator, b.denominator) * sp.sin(angle) * factor)
    return sp.Add(*total)

__all__ = [
    "angle_expansion", "Poly", "sum_of_angles", "TrigRing",
]
