"""Straight-line code from a canonical model's terms, without SymPy: multivariate Horner factoring
with shared sub-polynomials.

A canonical entry of M, C qd or G is a sum of rational multiples of monomials in the generators
s_i, c_i, qd_i, qdd_i (lesson 03). Evaluated as written it costs a multiplication per factor of
every term. Factoring out the generator that occurs in the most terms, p = v * p_v + p_rest,
and doing so again inside each part (a greedy multivariate Horner scheme), costs one
multiplication per factoring instead; a part that occurs again, in the same entry or another
(M's entries share much), is named once and reused. Measured against SymPy's
common-subexpression elimination on the same terms (the route before this one), operations for
M, C qd and G: the IRB 140 379, 2,365 and 50 where it gave 568, 2,365 and 43; a 7-joint Panda
1,200, 17,279 and 89 where it gave 6,371, 31,320 and 175; and, with tau recorded by
:mod:`irb140.tape`, ``numeric()`` in 0.06 s and 0.6 s instead of 1.3 s and 17 s on the 2-core
machine: code generation, not the derivation, was the cost of a first numeric function (issue 32).

The program is text in the common subset of Python and C (names, float literals, ``*``, ``+`` and
unary ``-``) built only from numbers and exponents, so no name from elsewhere can reach it.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np

SUM_CHUNK = 64  # terms per named partial sum: a long sum on one line is too deep for Python's compiler


@dataclass(frozen=True)
class TermProgram:
    """Straight-line code: ``definitions`` (name, expression text) in order, then ``outputs``.

    Parameters
    ----------
    inputs : tuple of str
        The argument names (``"q"``, ``"qd"``, ...), each a vector of joint values.
    definitions : tuple of (str, str)
        Each name defined once, from inputs, trigonometric names and earlier definitions.
    outputs : tuple of str
        The results: a name or a number.
    trig : tuple of (str, str)
        The names (c_i, s_i) standing for joint i's cosine and sine.
    used : frozenset of str
        The input and trigonometric names the program reads.
    arithmetic : int
        Multiplications, additions and negations in the definitions.

    Examples
    --------
    >>> program = horner_program([{(1, 1): Fraction(1), (1, 0): Fraction(2)}], ["s1", "c1"], ("q",),
    ...                          (("c1", "s1"),))
    >>> program.definitions
    (('x0', '2.0 + c1'), ('x1', 's1*x0'))
    >>> program.operation_count  # two, and one sine and one cosine
    4
    """

    inputs: tuple[str, ...]
    definitions: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]
    trig: tuple[tuple[str, str], ...]
    used: frozenset
    arithmetic: int

    @property
    def operation_count(self) -> int:
        """Operations, one per cosine or sine of a joint angle included (as ``Program`` counts them)."""
        return self.arithmetic + sum(1 for pair in self.trig for name in pair if name in self.used)


def horner_program(polynomials: Sequence[dict], names: Sequence[str], inputs: tuple[str, ...],
                   trig: tuple[tuple[str, str], ...]) -> TermProgram:
    """A :class:`TermProgram` for polynomials given as {exponents: Fraction} over the generators ``names``.

    Parameters
    ----------
    polynomials : sequence of dict
        One per output: exponent tuple (one per generator) -> rational coefficient.
    names : sequence of str
        The variable each generator is in the program (``s1``, ``c1``, ``qd1``, ``q3`` ...).
    inputs : tuple of str
        The program's arguments.
    trig : tuple of (str, str)
        The (cosine, sine) names of each joint.

    Returns
    -------
    TermProgram

    Raises
    ------
    ValueError
        For a coefficient beyond the range of a double.

    Examples
    --------
    The same sub-polynomial in two outputs is computed once:

    >>> program = horner_program([{(1, 1): Fraction(1, 2)}, {(1, 1): Fraction(1, 2)}], ["s1", "c1"], ("q",),
    ...                          (("c1", "s1"),))
    >>> program.outputs
    ('x1', 'x1')
    """
    emitter = _Emitter(list(names))
    outputs = tuple(emitter.polynomial(*_arrays(p, len(names))) if p else "0.0" for p in polynomials)
    return TermProgram(inputs, tuple(emitter.definitions), outputs, trig, frozenset(emitter.used), emitter.operations)


def _arrays(polynomial: dict, generators: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents (terms x generators) and coefficients (as doubles, what the program prints), the
    terms in ascending lexicographic order: a part split off keeps that order, so equal parts
    have equal bytes wherever they are met."""
    exponents = np.array(list(polynomial), dtype=np.int16).reshape(len(polynomial), generators)
    coefficients = np.array([_double(c) for c in polynomial.values()])
    order = np.lexsort(exponents.T[::-1])
    return exponents[order], coefficients[order]


class _Emitter:
    """Builds the definitions; remembers every sub-polynomial and monomial it has named."""

    def __init__(self, names: list[str]):
        self.names = names
        self.definitions: list[tuple[str, str]] = []
        self.named: dict = {}
        self.used: set[str] = set()
        self.operations = 0

    def define(self, text: str, operations: int) -> str:
        if text in self.named:
            return self.named[text]
        name = f"x{len(self.definitions)}"
        self.definitions.append((name, text))
        self.named[text] = name
        self.operations += operations
        return name

    def polynomial(self, exponents: np.ndarray, coefficients: np.ndarray) -> str:
        key = (exponents.shape, exponents.tobytes(), coefficients.tobytes())
        if key not in self.named:
            self.named[key] = self._factored(exponents, coefficients)
        return self.named[key]

    def _factored(self, exponents: np.ndarray, coefficients: np.ndarray) -> str:
        if len(coefficients) == 1:
            return self.term(exponents[0], coefficients[0])
        occurrences = np.count_nonzero(exponents, axis=0)
        variable = int(np.argmax(occurrences))  # the generator in the most terms, the first among equals
        if occurrences[variable] <= 1:  # no generator shared: a plain sum, in named chunks
            return self.sum([self.term(e, c) for e, c in zip(exponents, coefficients)])
        has = exponents[:, variable] > 0
        inner = exponents[has].copy()
        inner[:, variable] -= 1
        self.used.add(self.names[variable])
        product = f"{self.names[variable]}*{self.polynomial(inner, coefficients[has])}"
        if has.all():
            return self.define(product, 1)
        return self.define(f"{product} + {self.polynomial(exponents[~has], coefficients[~has])}", 2)

    def sum(self, parts: list[str]) -> str:
        while len(parts) > SUM_CHUNK:
            parts = [self.define(" + ".join(parts[k:k + SUM_CHUNK]), len(parts[k:k + SUM_CHUNK]) - 1)
                     for k in range(0, len(parts), SUM_CHUNK)]
        return parts[0] if len(parts) == 1 else self.define(" + ".join(parts), len(parts) - 1)

    def term(self, exponents: np.ndarray, coefficient: float) -> str:
        value = repr(float(coefficient))
        if not exponents.any():
            return value
        monomial = self.monomial(tuple(exponents.tolist()))
        if coefficient == 1:
            return monomial
        if coefficient == -1:
            return self.define(f"-{monomial}", 1)
        return self.define(f"{value}*{monomial}", 1)

    def monomial(self, exponents: tuple[int, ...]) -> str:
        key = ("monomial", exponents)
        if key not in self.named:
            last = max(i for i, power in enumerate(exponents) if power)
            self.used.add(self.names[last])
            if sum(exponents) == 1:
                self.named[key] = self.names[last]
            else:
                lowered = list(exponents)
                lowered[last] -= 1
                self.named[key] = self.define(f"{self.monomial(tuple(lowered))}*{self.names[last]}", 1)
        return self.named[key]


def _double(coefficient: Fraction) -> float:
    """The nearest double, which the program prints as text Python and C read back exactly."""
    try:
        return float(coefficient)
    except OverflowError:
        raise ValueError(f"code generation: the coefficient {coefficient} is beyond the range of a double") from None


__all__ = ["horner_program", "TermProgram"]
