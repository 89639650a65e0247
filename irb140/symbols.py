"""The joint symbols, one family for the whole package: q_i, qd_i, qdd_i (real), 1-based names.

Every module that makes expressions in the joints (the derivation, the model files, code
generation) takes its symbols from here, so that an expression from one is an expression in the
same symbols for all of them.
"""

from __future__ import annotations

import sympy as sp


def joint_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """The symbols q1..qn, qd1..qdn, qdd1..qddn (real).

    Example:
        >>> joint_symbols(2)
        ((q1, q2), (qd1, qd2), (qdd1, qdd2))
    """
    make = lambda prefix: tuple(sp.symbols(f"{prefix}1:{n + 1}", real=True))  # noqa: E731
    return make("q"), make("qd"), make("qdd")

__all__ = [
    "joint_symbols",
]
