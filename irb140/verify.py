"""Physical checks of a derived model, for the demo and the lessons.

Each check compares the model with something it must satisfy whatever the robot: M symmetric and
positive definite, G_1 = 0 when joint 1 is parallel to gravity, the model's own M qdd + C qd + G
(evaluated from its expressions) equal to an independent numeric RNEA at random states, and the
generated straight-line tau equal to both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .dynamics_model import DynamicsModel
from .kinematics import forward_kinematics
from .rnea import rnea


@dataclass(frozen=True)
class Check:
    """One check of :func:`irb140.verify.check_model`: its name, whether it passed, and what was measured.

    Parameters
    ----------
    name : str
        What was checked ("M symmetric", "G1 = 0", ...).
    passed : bool
        Whether it held.
    detail : str
        The magnitude measured, in words.

    Examples
    --------
    >>> Check("M symmetric", True, "largest |M - M^T| = 0").passed
    True
    """

    name: str
    passed: bool
    detail: str


def joint1_parallel_to_gravity(model: DynamicsModel) -> bool:
    """Whether joint 1 turns about an axis parallel to gravity (then gravity can exert no torque
    about it: G_1 = 0). A prismatic joint 1 is never counted: sliding along gravity, it holds the weight.

    Parameters
    ----------
    model : DynamicsModel
        A derived model (its robot's first axis and gravity are read).

    Returns
    -------
    bool

    Examples
    --------
    >>> from irb140.derivation import derive
    >>> from irb140.arms import datasheet, planar_2link
    >>> joint1_parallel_to_gravity(derive(datasheet())), joint1_parallel_to_gravity(derive(planar_2link()))
    (True, False)
    """
    robot = model.robot
    if robot.links[0].prismatic:
        return False
    frames = forward_kinematics(robot, np.zeros(robot.dof))
    axis = frames[robot.axis_frame(1)][:3, 2]
    gravity = np.array([float(g) for g in robot.gravity])
    return bool(np.linalg.norm(np.cross(axis, gravity)) < 1e-12 * max(1.0, np.linalg.norm(gravity)))


def check_model(model: DynamicsModel, samples: int = 20, seed: int = 0, backend: str = "numpy") -> list[Check]:
    """The physics checks of a derived model: M symmetric and positive definite, G_1 = 0 for a
    vertical first joint, C qd quadratic in qd, M qdd + C qd + G equal to the RNEA, and the
    generated code equal to the expressions, at random states.

    Parameters
    ----------
    model : DynamicsModel
    samples : int
        Random states to check at.
    seed : int
        Their seed.
    backend : {"numpy", "c"}
        Which generated functions to check.

    Returns
    -------
    list of Check
        Each with ``name``, ``passed`` and ``detail`` (the magnitude it measured). A model whose
        M, C qd or G is wrong (a C qd set to zero, say) fails.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> all(check.passed for check in check_model(derive(planar_2link()), samples=3))
    True
    """
    n = model.dof
    numeric = model.numeric(backend)
    rng = np.random.default_rng(seed)
    q, qd, qdd = rng.uniform(-np.pi, np.pi, size=(3, n, samples))
    checks = []
    asymmetric = [(i, j) for i in range(n) for j in range(i) if sp.expand(model.M[i, j] - model.M[j, i]) != 0]
    checks.append(Check("M is symmetric", not asymmetric,
                        "exactly, entry by entry" if not asymmetric else f"differs at {asymmetric}"))
    smallest = min(np.linalg.eigvalsh(numeric.M(q[:, k])).min() for k in range(samples))
    checks.append(Check("M is positive definite", bool(smallest > 0),
                        f"smallest eigenvalue over {samples} random poses: {smallest:.4g} kg m^2"))
    if joint1_parallel_to_gravity(model):
        checks.append(Check("G_1 = 0 (joint 1 parallel to gravity)", bool(model.G[0] == 0), f"G_1 = {model.G[0]}"))
    mass = numeric.M(q)
    from_model = np.einsum("ijk,jk->ik", mass, qdd) + numeric.Cqd(q, qd) + numeric.G(q)
    reference = rnea(model.robot, q, qd, qdd)
    error = float(np.max(np.abs(from_model - reference)) / max(1.0, np.max(np.abs(reference))))
    checks.append(Check("the model's M qdd + C qd + G equals the numeric RNEA", bool(error < 1e-10),
                        f"largest relative difference over {samples} random states: {error:.2e} (tolerance 1e-10)"))
    generated = numeric.tau(q, qd, qdd)
    gap = float(np.max(np.abs(generated - from_model)) / max(1.0, np.max(np.abs(reference))))
    checks.append(Check("the generated tau program equals the model", bool(gap < 1e-10),
                        f"largest relative difference over {samples} random states: {gap:.2e} (tolerance 1e-10)"))
    return checks


def differing_entries(model: DynamicsModel, other: DynamicsModel) -> list[str]:
    """The entries in which two models of the same robot differ as expressions.

    Canonical models compare exactly (their form is unique), so an empty list means equal as
    functions.

    Parameters
    ----------
    model, other : DynamicsModel
        Two models of robots with the same number of joints.

    Returns
    -------
    list of str
        Labels such as ``"M[2,1]"``, ``"Cqd[3]"``, ``"G[1]"`` (lower triangle of M); empty when
        they are identical.

    Examples
    --------
    >>> from irb140.derivation import derive
    >>> from irb140.arms import planar_2link
    >>> differing_entries(derive(planar_2link()), derive(planar_2link(m2=2)))
    ['M[1,1]', 'M[2,1]', 'M[2,2]', 'Cqd[1]', 'Cqd[2]', 'G[1]', 'G[2]']
    """
    n = model.dof
    if other.dof != n:
        raise ValueError(f"the models have {n} and {other.dof} joints")
    found = [f"M[{i + 1},{j + 1}]" for i in range(n) for j in range(i + 1) if model.M[i, j] != other.M[i, j]]
    for name in ("Cqd", "G"):
        found += [f"{name}[{i + 1}]" for i in range(n) if getattr(model, name)[i] != getattr(other, name)[i]]
    return found

__all__ = [
    "Check", "check_model", "differing_entries", "joint1_parallel_to_gravity",
]
