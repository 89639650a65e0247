"""The derived dynamics as a value: :class:`DynamicsModel`, tau = M(q) qdd + C(q, qd) qd + G(q) (eq. 1).

A model holds its SymPy matrices, or, when it was derived in the canonical form, the canonical
polynomials from which the matrices are built on first use; it knows its Christoffel symbols and
Coriolis matrix, substitutes numbers for symbolic parameters, and turns itself into numeric
functions (:meth:`DynamicsModel.numeric`, the paper's ``matlabFunction`` step).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import sympy as sp

from .codegen import numeric_dynamics
from .drives import check_drive_train, DrivenDynamics, DriveTrain, friction_law, with_drives
from .robot import exact, Robot, substitution
from .ring import TrigRing
from .symbols import model_entries


class _FromPolynomials:
    """A matrix field of :class:`DynamicsModel` that, when the model was made from canonical
    polynomials, is turned into SymPy expressions on first use (for a dense 10-link chain that
    conversion costs far more than the derivation, and much work never needs it)."""

    def __set_name__(self, owner, name):
        self.name, self.slot = name, f"_{name}"

    def __get__(self, model, owner=None):
        if model is None:
            return None  # the dataclass default
        value = model.__dict__.get(self.slot)
        if value is None and model.polynomials is not None:
            value = model.__dict__[self.slot] = model._matrix_from_polynomials(self.name)
        return value

    def __set__(self, model, value):
        model.__dict__[self.slot] = value


@dataclass(frozen=True)
class DynamicsModel:
    """The derived dynamics tau = M(q) qdd + C(q, qd) qd + G(q) (eq. 1) and facts about its making.

    ``M`` is n x n (symmetric), ``Cqd`` and ``G`` are n x 1, all SymPy matrices in the symbols
    ``q``, ``qd``. ``timings`` holds seconds per phase, ``sizes`` operation counts (and, for the
    canonical level, the number of terms of the canonical polynomials). A canonical model also
    keeps its ``polynomials`` (elements of :class:`irb140.ring.TrigRing` keyed by
    :func:`irb140.symbols.model_entries`: ``("M", i, j)`` for i >= j, ``("Cqd", i)``, ``("G", i)``);
    its SymPy matrices are built from them when first used. A model given explicit matrices
    (``dataclasses.replace(model, Cqd=...)``) drops the polynomials, so the two never disagree.
    :meth:`numeric` is made once per backend and kept with the model.

    Attributes
    ----------
    robot : Robot
        The robot it was derived for.
    simplify : str
        Its level.
    q, qd, qdd : tuple of sympy.Symbol
        The joint symbols.
    M, Cqd, G : sympy.Matrix
        The mass matrix (n x n), C(q, qd) qd and G(q) (n x 1).
    method, timings, sizes
        How it was derived, seconds per phase, operation counts.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> model = derive(planar_2link())
    >>> model.G[1]
    -981*sin(q1)*sin(q2)/200 + 981*cos(q1)*cos(q2)/200
    >>> model.numeric().M([0.0, 0.0]).round(3).tolist()
    [[2.7, 0.85], [0.85, 0.35]]
    """

    robot: Robot
    simplify: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    M: sp.Matrix = _FromPolynomials()
    Cqd: sp.Matrix = _FromPolynomials()
    G: sp.Matrix = _FromPolynomials()
    method: str = "sequential"
    timings: dict = field(default_factory=dict)
    sizes: dict = field(default_factory=dict)
    polynomials: dict | None = field(default=None, repr=False, compare=False)
    _numeric: dict = field(default_factory=dict, init=False, repr=False, compare=False)  # backend -> functions

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_numeric"] = {}  # compiled functions stay in their process
        return state

    def __post_init__(self):
        given = [self.__dict__.get(f"_{name}") is not None for name in ("M", "Cqd", "G")]
        if any(given) and self.polynomials is not None:
            object.__setattr__(self, "polynomials", None)
        elif not all(given) and self.polynomials is None:
            raise ValueError("DynamicsModel: give M, Cqd and G, or the canonical polynomials")

    def _matrix_from_polynomials(self, name: str) -> sp.Matrix:
        trig, n = self.robot.ring(), self.dof

        def entry(*key):
            return trig.to_expr(self.polynomials[key], self.q, self.qd, self.qdd)
        if name == "M":
            lower = {(i, j): entry("M", i, j) for j in range(n) for i in range(j, n)}
            return sp.Matrix(n, n, lambda i, j: lower[(max(i, j), min(i, j))])
        return sp.Matrix([entry(name, i) for i in range(n)])

    @property
    def dof(self) -> int:
        return self.robot.dof

    def _summary(self) -> list[str]:
        """What the one-line and the notebook summaries say (never the matrices, which a canonical
        model builds only on first use: a 6-joint model's M alone prints to hundreds of kB)."""
        said = [f"{self.dof} joints", f"simplify={self.simplify!r}", f"method={self.method!r}"]
        if "terms" in self.sizes:
            said.append(f"{self.sizes['terms']:,} terms")
        if "total" in self.sizes:
            said.append(f"{self.sizes['total']:,} operations")
        if "total" in self.timings:
            said.append(f"derived in {self.timings['total']:.2g} s")
        return said

    def __repr__(self) -> str:
        return f"DynamicsModel({self.robot.name!r}: {', '.join(self._summary())})"

    def _repr_html_(self) -> str:
        """The summary as a small table in a notebook, with where the matrices are."""
        import html

        rows = "".join(f"<tr><td>{html.escape(item)}</td></tr>" for item in self._summary())
        return (f"<table><caption>DynamicsModel of {html.escape(self.robot.name)}</caption>{rows}<tr><td>"
                "<code>model.M</code>, <code>model.Cqd</code>, <code>model.G</code>: the matrices; "
                "<code>model.numeric()</code>: fast functions</td></tr></table>")

    def tau(self) -> sp.Matrix:
        """M qdd + C qd + G, the right-hand side of eq. (1)."""
        return self.M * sp.Matrix(self.qdd) + self.Cqd + self.G

    def canonical_ring(self) -> tuple[TrigRing, list, list, list]:
        """M, Cqd and G as canonical ring elements (whatever this model's simplification level)."""
        trig = self.robot.ring()
        n = self.dof
        if self.polynomials is not None:
            poly = self.polynomials
            M = [[poly["M", max(i, j), min(i, j)] for j in range(n)] for i in range(n)]
            return trig, M, [poly["Cqd", i] for i in range(n)], [poly["G", i] for i in range(n)]
        to_ring = lambda e: trig.from_expr(e, self.q, self.qd, self.qdd)  # noqa: E731
        M = [[to_ring(self.M[i, j]) if i >= j else None for j in range(n)] for i in range(n)]
        M = [[M[i][j] if i >= j else M[j][i] for j in range(n)] for i in range(n)]
        return trig, M, [to_ring(x) for x in self.Cqd], [to_ring(x) for x in self.G]

    def _christoffel_ring(self):
        trig, M, _, _ = self.canonical_ring()
        n = self.dof
        dM = [[[trig.diff_q(M[i][j], k) for k in range(n)] for j in range(n)] for i in range(n)]
        return trig, [[[(dM[i][j][k] + dM[i][k][j] - dM[j][k][i]) / 2 for k in range(n)] for j in range(n)]
                      for i in range(n)]

    def christoffel(self) -> list[list[list[sp.Expr]]]:
        """Christoffel symbols of the first kind, Gamma[i][j][k] = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)."""
        trig, gamma = self._christoffel_ring()
        return [[[trig.to_expr(g, self.q, self.qd, self.qdd) for g in row] for row in plane] for plane in gamma]

    def coriolis_ring(self) -> tuple[TrigRing, list[list]]:
        """C(q, qd) as canonical ring elements, C_ij = sum_k Gamma_ijk qd_k (see :meth:`coriolis_matrix`)."""
        trig, gamma = self._christoffel_ring()
        n = self.dof
        return trig, [[sum((gamma[i][j][k] * trig.qd[k] for k in range(n)), trig.zero) for j in range(n)]
                      for i in range(n)]

    def coriolis_matrix(self) -> sp.Matrix:
        """C(q, qd) with C_ij = sum_k Gamma_ijk qd_k (beyond the paper): C qd equals Cqd and
        dM/dt - 2C is skew-symmetric for this choice. Canonical form."""
        trig, C = self.coriolis_ring()
        n = self.dof
        return sp.Matrix(n, n, lambda i, j: trig.to_expr(C[i][j], self.q, self.qd, self.qdd))

    def subs(self, values: dict) -> "DynamicsModel":
        """The model with numbers for its symbolic parameters: that of ``robot.subs(values)``.

        ``values`` maps parameter symbols (or their names) to numbers, read as
        :func:`irb140.robot.substitution` reads them (text never runs as code), e.g.
        ``irb140.robot.parameter_values(paper())`` for a model of ``symbolic_robot(paper())``.
        The canonical form stays canonical (expanded), so the result can be compared exactly.
        """
        values = substitution(values, self.robot.parameter_symbols())
        if self.simplify == "canonical":
            def sub(e):
                return sp.expand(e.xreplace(values))
        else:
            def sub(e):
                return e.xreplace(values)
        return replace(self, robot=self.robot.subs(values), M=self.M.applyfunc(sub), Cqd=self.Cqd.applyfunc(sub),
                       G=self.G.applyfunc(sub), polynomials=None)

    def numeric(self, backend: str = "numpy"):
        """Fast numeric callables M(q), Cqd(q, qd), G(q), tau(q, qd, qdd) and the Coriolis matrix
        C(q, qd) (the matlabFunction step), made on the first call for each backend and kept with
        the model: later calls return the same functions at once."""
        if backend not in self._numeric:
            self._numeric[backend] = numeric_dynamics(self, backend=backend)
        return self._numeric[backend]

    def with_drives(self, drives: DriveTrain) -> "DrivenModel":
        """This model with a drive train's terms (beyond the paper): see :class:`DrivenModel`."""
        return DrivenModel(self, check_drive_train(drives, self.dof))


@dataclass(frozen=True)
class DrivenModel:
    """The derived dynamics with drive-train terms (beyond the paper, :mod:`irb140.drives`)::

        tau = (M(q) + diag(N^2 I_m)) qdd + C(q, qd) qd + G(q) + F(qd),
        F_i(qd) = F_v,i qd_i + F_c,i tanh(qd_i / v_s).

    ``M``, ``Cqd``, ``G`` and ``F`` are SymPy matrices in the model's symbols, with the drive
    values as exact numbers (their decimal text: 0.1 -> 1/10); ``numeric()`` gives the same
    functions as numbers (the model's generated code plus the drive terms). Build one with
    ``model.with_drives(drives)``.

    Parameters
    ----------
    model : DynamicsModel
        The rigid-body model.
    drives : DriveTrain
        Gear ratios, rotor inertias and friction per joint.

    Examples
    --------
    >>> from irb140.derivation import derive
    >>> from irb140.drives import drive_train
    >>> from irb140.arms import planar_2link
    >>> driven = derive(planar_2link()).with_drives(drive_train(2, viscous=0.5, coulomb=1, gear_ratio=10,
    ...                                                                     rotor_inertia=0.001))
    >>> driven.F[0], driven.M[1, 1] - driven.model.M[1, 1]
    (qd1/2 + tanh(100*qd1), 1/10)
    """

    model: DynamicsModel
    drives: DriveTrain

    def _exact(self, joint: int, name: str) -> sp.Expr:
        return exact(getattr(self.drives.drives[joint], name), f"drives {name}, joint {joint + 1}")

    @property
    def M(self) -> sp.Matrix:
        reflected = [self._exact(j, "gear_ratio") ** 2 * self._exact(j, "rotor_inertia") for j in range(self.model.dof)]
        return self.model.M + sp.diag(*reflected)

    @property
    def Cqd(self) -> sp.Matrix:
        return self.model.Cqd

    @property
    def G(self) -> sp.Matrix:
        return self.model.G

    @property
    def F(self) -> sp.Matrix:
        """The friction torques F(qd), n x 1."""
        scale = exact(self.drives.coulomb_scale, "drives coulomb_scale")
        return sp.Matrix([friction_law(self._exact(j, "viscous"), self._exact(j, "coulomb"), qd, scale, sp.tanh)
                          for j, qd in enumerate(self.model.qd)])

    def tau(self) -> sp.Matrix:
        """The right-hand side above: M qdd + C qd + G + F."""
        return self.M * sp.Matrix(self.model.qdd) + self.Cqd + self.G + self.F

    def numeric(self, backend: str = "numpy") -> DrivenDynamics:
        """The model's numeric functions with the drive terms (:func:`irb140.drives.with_drives`)."""
        return with_drives(self.model.numeric(backend=backend), self.drives)


def operation_counts(model: DynamicsModel) -> dict:
    """Operation counts (SymPy's ``count_ops``) of M (lower triangle), Cqd and G, and their sum.

    A canonical model counts from its polynomials' terms (:meth:`TrigRing.operation_count`, the
    same numbers without building the SymPy expressions). The paper's Table II reports such counts.

    Parameters
    ----------
    model : DynamicsModel
        A derived model, at any level.

    Returns
    -------
    dict
        ``{"M": int, "Cqd": int, "G": int, "total": int}``.

    Examples
    --------
    >>> from irb140.derivation import derive
    >>> from irb140.arms import planar_2link
    >>> counts = operation_counts(derive(planar_2link()))
    >>> counts["total"] == counts["M"] + counts["Cqd"] + counts["G"]
    True
    """
    n = model.dof
    if model.polynomials is not None:
        trig = model.robot.ring()
        counts = {"M": 0, "Cqd": 0, "G": 0}
        for key in model_entries(n):
            counts[key[0]] += trig.operation_count(model.polynomials[key])
    else:
        counts = {
            "M": sum(int(sp.count_ops(model.M[i, j])) for j in range(n) for i in range(j, n)),
            "Cqd": sum(int(sp.count_ops(x)) for x in model.Cqd),
            "G": sum(int(sp.count_ops(x)) for x in model.G),
        }
    counts["total"] = sum(counts.values())
    return counts

__all__ = [
    "DrivenModel", "DynamicsModel", "operation_counts",
]
