"""The joint symbols, one family for the whole package: q_i, qd_i, qdd_i (real), 1-based names.

Every module that makes expressions in the joints (the derivation, the model files, code
generation) takes its symbols from here, so that an expression from one is an expression in the
same symbols for all of them.
"""

from __future__ import annotations

import sympy as sp


def joint_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """The real symbols q1..qn, qd1..qdn, qdd1..qddn.

    Parameters
    ----------
    n : int
        The number of joints.

    Returns
    -------
    (tuple, tuple, tuple)
        Positions, velocities, accelerations.

    Examples
    --------
    >>> joint_symbols(2)
    ((q1, q2), (qd1, qd2), (qdd1, qdd2))
    """
    make = lambda prefix: tuple(sp.symbols(f"{prefix}1:{n + 1}", real=True))  # noqa: E731
    return make("q"), make("qd"), make("qdd")

def model_entries(n: int) -> list[tuple]:
    """The keys of a derived model's entries, 0-based, in order.

    ``("M", i, j)`` for the lower triangle (i >= j, column by column), ``("Cqd", i)``,
    ``("G", i)``: one statement of the keys every derivation, model file and count uses.

    Parameters
    ----------
    n : int
        The number of joints.

    Returns
    -------
    list of tuple

    Examples
    --------
    >>> model_entries(2)
    [('M', 0, 0), ('M', 1, 0), ('M', 1, 1), ('Cqd', 0), ('Cqd', 1), ('G', 0), ('G', 1)]
    """
    return ([("M", i, j) for j in range(n) for i in range(j, n)] + [("Cqd", i) for i in range(n)]
            + [("G", i) for i in range(n)])


def entry_label(key: tuple) -> str:
    """The label the lessons print for a model entry (1-based).

    Parameters
    ----------
    key : tuple
        ``("M", i, j)``, ``("Cqd", i)`` or ``("G", i)``, 0-based.

    Returns
    -------
    str

    Examples
    --------
    >>> entry_label(("M", 1, 0)), entry_label(("G", 0))
    ('M[2,1]', 'G[1]')
    """
    return f"{key[0]}[{','.join(str(k + 1) for k in key[1:])}]"


__all__ = ["entry_label", "joint_symbols", "model_entries"]
