"""Straight-line code recorded from arithmetic: the RNEA run once on recording values.

:func:`irb140.rnea.rnea_generic` is written once for any arithmetic. Run on :class:`_Recorded`
values, each addition, subtraction, multiplication or negation becomes one line of a program
(a tape); a line met again (the same operation on the same operands, in either order where
the operation commutes) is the earlier one, exact zeros and ones fold away, and lines no output
reaches are dropped. For the IRB 140 that is the whole of tau(q, qd, qdd) in a few
milliseconds, in fewer operations than SymPy's common-subexpression elimination of the same
recursion found in a few tenths of a second (the route before this one; ``bench numeric``
records the counts). The program is a :class:`irb140.horner.TermProgram`, printed to NumPy and C
like the model's own entries.
"""

from __future__ import annotations

from .horner import TermProgram
from .kinematics import link_constants
from .rnea import rnea_generic
from .robot import Robot

Number = (int, float)


class _Tape:
    """The lines recorded so far, each named once."""

    def __init__(self):
        self.lines: list[tuple[str, str, tuple]] = []  # (name, text, the names it reads)
        self.seen: dict = {}
        self.negated: dict = {}  # name of a negation -> the name it negates

    def record(self, operation: str, left, right=None) -> "_Recorded":
        operands = (left, right) if operation in ("+", "*") else (left,) if right is None else (left, right)
        key = (operation, *sorted(operands)) if operation in ("+", "*") else (operation, *operands)
        if key not in self.seen:
            name = f"r{len(self.lines)}"
            text = {"+": f"{left} + {right}", "-": f"{left} - {right}", "*": f"{left}*{right}",
                    "neg": f"-{left}"}[operation]
            self.lines.append((name, text, tuple(o for o in operands if not _is_literal(o))))
            if operation == "neg":
                self.negated[name] = left
            self.seen[key] = _Recorded(self, name)
        return self.seen[key]


def _is_literal(text: str) -> bool:
    return not text[0].isalpha()


def _literal(value) -> str:
    return repr(float(value))


class _Recorded:
    """A value of the program: arithmetic on it records a line."""

    __slots__ = ("tape", "name")

    def __init__(self, tape: _Tape, name: str):
        self.tape, self.name = tape, name

    def __add__(self, other):
        return _add(self, other)

    def __radd__(self, other):
        return _add(other, self)

    def __sub__(self, other):
        return _add(self, _mul(-1, other))

    def __rsub__(self, other):
        return _add(other, _mul(-1, self))

    def __mul__(self, other):
        return _mul(self, other)

    def __rmul__(self, other):
        return _mul(other, self)

    def __neg__(self):
        return _mul(-1, self)


def _operand(value) -> str:
    return value.name if isinstance(value, _Recorded) else _literal(value)


def _add(a, b):
    if isinstance(a, Number) and isinstance(b, Number):
        return a + b
    if isinstance(a, Number) and a == 0:
        return b
    if isinstance(b, Number) and b == 0:
        return a
    tape = a.tape if isinstance(a, _Recorded) else b.tape
    for first, second in ((a, b), (b, a)):  # a + (-x) is a - x: one operation, not two
        if isinstance(second, _Recorded) and second.name in tape.negated:
            return tape.record("-", _operand(first), tape.negated[second.name])
    return tape.record("+", _operand(a), _operand(b))


def _mul(a, b):
    if isinstance(a, Number) and isinstance(b, Number):
        return a * b
    for factor, value in ((a, b), (b, a)):
        if isinstance(factor, Number):
            if factor == 0:
                return 0
            if factor == 1:
                return value
            if factor == -1:
                tape = value.tape
                if value.name in tape.negated:  # -(-x) is x
                    return _Recorded(tape, tape.negated[value.name])
                return tape.record("neg", value.name)
    tape = a.tape if isinstance(a, _Recorded) else b.tape
    return tape.record("*", _operand(a), _operand(b))


def _number(value):
    """An exact value of the robot as a float, an exact whole number as an int (so 0 and 1 fold)."""
    number = float(value)
    return int(number) if number.is_integer() and abs(number) < 2**53 else number


def rnea_program(robot: Robot, accelerations: bool = True, gravity: bool = True) -> TermProgram:
    """The RNEA (eqs. 14-22) recorded as straight-line code for tau(q, qd, qdd).

    Parameters
    ----------
    robot : Robot
        A numeric robot.
    accelerations : bool
        Include qdd (False drops the inertial term; the inputs are then q and qd).
    gravity : bool
        Include gravity. With both False the program computes C(q, qd) qd.

    Returns
    -------
    TermProgram

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> program = rnea_program(planar_2link())
    >>> program.inputs, len(program.outputs)
    (('q', 'qd', 'qdd'), 2)
    """
    n = robot.dof
    tape = _Tape()
    c, s = ([_Recorded(tape, f"{kind}{i + 1}") for i in range(n)] for kind in "cs")
    qd = [_Recorded(tape, f"qd{i + 1}") for i in range(n)]
    qdd = [_Recorded(tape, f"qdd{i + 1}") for i in range(n)] if accelerations else [0] * n
    positions = [_Recorded(tape, f"q{i + 1}") for i in range(n)]
    vector = [_number(g) for g in robot.gravity] if gravity else [0, 0, 0]
    tau = rnea_generic(robot, link_constants(robot, _number), c, s, qd, qdd, vector, positions=positions)
    outputs = tuple(_operand(value) for value in tau)
    needed = {name for name in outputs if not _is_literal(name)}
    kept = []
    for name, text, reads in reversed(tape.lines):  # the lines some output reaches, in order
        if name in needed:
            kept.append((name, text))
            needed.update(reads)
    kept.reverse()
    defined = {name for name, _ in kept}
    used = frozenset(needed - defined)
    inputs = ("q", "qd", "qdd") if accelerations else ("q", "qd")
    trig = tuple((f"c{i + 1}", f"s{i + 1}") for i in range(n))
    return TermProgram(inputs, tuple(kept), outputs, trig, used, len(kept))


__all__ = ["rnea_program"]
