"""The checkers of lesson 11 (control with the derived model).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows. The model's functions a law needs (G, or M, C qd and G) are handed to the
student's function, so it is their law that is checked, on states they never saw; the hidden
tests hand in another arm's (the paper's Table I IRB 140), so that a law that ignores them and
computes the lesson's arm some other way fails there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..arms import datasheet, paper
from ..cache import load_or_derive
from ..simulate import fixed_step, PDLaw
from ..trajectory import joint_path
from ._runner import model_functions
from .feedback import call_student, checked_array, compare, Feedback, own, own_function, random_states, run_check
from .graded import Exercise

GAINS = (np.array([400.0, 300.0, 250.0, 80.0, 60.0, 40.0]), np.array([40.0, 30.0, 25.0, 8.0, 6.0, 4.0]))
"""Kp and Kd of the checks, one per joint (different per joint: a law must not mix them up)."""

# a student's law may not hand the work to the package: its laws and loops (everything simulate has, the law
# classes and their __call__ too; named one by one, so that a graded answer that reaches for one is refused by name),
# the adaptive law and its regressor (control, regressor, identification: Y(q, qd, qd, qdd) pi is M qdd + C qd + G),
# or the RNEA (which gives M qdd + C qd + G of an arm without the model's functions)
_LAWS = (own_function("simulate", "accelerations", "computed_torque", "feedforward", "fixed_step", "forward_dynamics",
                      "inverse_dynamics", "InverseDynamics", "kinetic_energy", "pd_control", "PDLaw",
                      "potential_energy", "RneaTorques", "Simulation", "tracking_error", "__call__")
         | own("control", "regressor", "identification") | own_function("rnea", "rnea", "rnea_generic"))
# writing the loop is the exercise: the package's loops, forward dynamics and RK4 steps stay out of it (simulate
# itself stays: the law handed in is its PDLaw)
_LOOPS = (own_function("simulate", "accelerations", "computed_torque", "feedforward", "fixed_step", "forward_dynamics",
                       "inverse_dynamics", "pd_control", "tracking_error")
          | own_function("codegen", "rk4_step") | own_function("drives", "rk4_step") | own("control", "regressor"))
TOLERANCE_LOOP = 1e-10
"""The loop's tolerance: far below classical RK4's own error at the coarse case's step (about 1e-6), far above
the round-off between equivalent ways of writing it (about 1e-15), so that only classical RK4 passes."""


@functools.lru_cache(maxsize=2)
def _model_functions(hidden: bool = False):
    """An arm and its model's G(q), M(q), C(q, qd) qd and forward dynamics (the NumPy functions of
    its derived model: what the lesson's laws use, and code the student's law may call): the
    datasheet IRB 140 (the lesson's), or for the hidden tests the paper's Table I arm. Plain
    functions (:func:`irb140.exercises._runner.model_functions`), not the model's bound methods, so
    that the student's code cannot reach the model's object (its ``tau`` is the RNEA, its compiled
    ``rk4`` step the loop of exercise 4). Made once: grading hands the same functions' counterparts,
    built by the same code, to the student's law in its sandbox."""
    robot = paper() if hidden else datasheet()
    functions = model_functions(load_or_derive(robot).numeric())
    return robot, functions["G"], functions["M"], functions["Cqd"], functions["accel"]


def _gains(rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
    if rng is None:
        return GAINS
    kp = rng.uniform(20, 500, 6).round(1)
    return kp, (2 * np.sqrt(kp) * rng.uniform(0.5, 1.5, 6)).round(2)


def check_pd_gravity(pd_gravity: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 11: ``pd_gravity(q, qd, q_goal, kp, kd, gravity)`` -> tau = Kp (q_goal - q) - Kd qd + G(q),
    the PD law with gravity compensation for holding ``q_goal`` (``kp``, ``kd``: one gain per joint;
    ``gravity(q)``: the model's G).

    Parameters
    ----------
    pd_gravity : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the gains, states and goal from it instead of the lesson's, and hand in another arm's G
        (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> print(check_pd_gravity(lambda q, qd, q_goal, kp, kd, gravity: kp * (q_goal - q) - kd * qd + gravity(q)).status)
    correct
    """
    exercise = "PD with gravity compensation"
    robot, gravity, _, _, _ = _model_functions(rng is not None)
    kp, kd = _gains(rng)
    states = random_states(robot.dof, count=3, seed=11, rng=rng)
    goal = np.deg2rad([10.0, -20.0, 30.0, 0.0, 45.0, -10.0]) if rng is None else rng.uniform(-1.0, 1.0, 6)
    references = [(q, qd, kp * (goal - q) - kd * qd + gravity(q), gravity(q)) for q, qd, _ in states]

    def body():
        result = None
        for q, qd, expected, G in references:
            answer = checked_array(call_student(pd_gravity, q, qd, goal, kp, kd, gravity, forbidden=_LAWS),
                                   (robot.dof,), "the torques")
            mistakes = {"+Kd qd (damping that pushes the motion on instead of braking it)": expected + 2 * kd * qd,
                        "no gravity term (the plain PD law, which sags under the arm's weight)": expected - G,
                        "G subtracted instead of added": expected - 2 * G,
                        "Kp (q - q_goal) (the error's sign turned round)": expected - 2 * kp * (goal - q)}
            result = compare(exercise, answer, expected, 1e-9, lambda i: f"joint {i[0] + 1}'s torque", " N m", mistakes)
            if not result.passed:
                return result
        return result
    return run_check(exercise, "Spring towards the goal, damper on the rate, and the model's gravity added so that "
                          "the spring has no weight to hold: Kp (q_goal - q) - Kd qd + G(q).", body)


def check_computed_torque(computed_torque_law: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 11: ``computed_torque_law(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G)`` -> tau =
    M(q) (qdd_d + Kd (qd_d - qd) + Kp (q_d - q)) + Cqd(q, qd) + G(q), the computed-torque law
    (``M``, ``Cqd``, ``G``: the model's functions).

    Parameters
    ----------
    computed_torque_law : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the gains and states from it instead of the lesson's, and hand in another arm's M, C qd
        and G (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_computed_torque(None).status
    'not done'
    """
    exercise = "computed-torque law"
    robot, gravity, mass_matrix, coriolis, _ = _model_functions(rng is not None)
    kp, kd = _gains(rng)
    desired = random_states(robot.dof, count=3, seed=12, rng=rng)
    actual = random_states(robot.dof, count=3, seed=13, rng=rng)
    references = []
    for (q_d, qd_d, qdd_d), (q, qd, _) in zip(desired, actual):
        M, Cqd, G = mass_matrix(q), coriolis(q, qd), gravity(q)
        command = qdd_d + kd * (qd_d - qd) + kp * (q_d - q)
        references.append(((q, qd, q_d, qd_d, qdd_d), M @ command + Cqd + G, {
            "M applied to the desired acceleration only (qdd_d), the PD terms left outside M":
                M @ qdd_d + kd * (qd_d - qd) + kp * (q_d - q) + Cqd + G,
            "no C qd term (the velocity coupling left uncompensated)": M @ command + G,
            "Kp and Kd swapped": M @ (qdd_d + kp * (qd_d - qd) + kd * (q_d - q)) + Cqd + G,
            "no gravity term": M @ command + Cqd}))

    def body():
        result = None
        for arguments, expected, mistakes in references:
            answer = checked_array(call_student(computed_torque_law, *arguments, kp, kd, mass_matrix, coriolis, gravity,
                                                forbidden=_LAWS), (robot.dof,), "the torques")
            result = compare(exercise, answer, expected, 1e-8, lambda i: f"joint {i[0] + 1}'s torque", " N m", mistakes)
            if not result.passed:
                return result
        return result
    return run_check(exercise, "Ask the model for the torque of the acceleration you want: the desired acceleration "
                          "plus the PD correction, through M(q), then add C qd and G.", body)


def check_rms_error(rms_error: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 11: ``rms_error(q, q_desired)`` -> the rms tracking error (rad), sqrt of the mean over
    the samples of |q - q_desired|^2 (the squared error summed over the joints), for q of shape (n, N).

    Parameters
    ----------
    rms_error : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the gains, states and errors from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_rms_error(lambda q, q_d: float(np.sqrt(np.mean(np.sum((q - q_d) ** 2, axis=0))))).passed
    True
    """
    exercise = "rms tracking error"
    joints, samples = 6, 400
    if rng is None:
        rng = np.random.default_rng(14)
    else:
        joints, samples = int(rng.integers(2, 8)), int(rng.integers(50, 600))
    q_desired = rng.uniform(-1.0, 1.0, (joints, samples))
    q = q_desired + rng.normal(0.0, 1e-3, (joints, samples)) * np.arange(1, joints + 1)[:, None]
    error = q - q_desired
    expected = float(np.sqrt(np.mean(np.sum(error ** 2, axis=0))))
    mistakes = {"the mean of the squares without the square root": np.mean(np.sum(error ** 2, axis=0)),
                "the mean over joints and samples together (sqrt(mean(e^2)): the joints averaged, not summed)":
                    float(np.sqrt(np.mean(error ** 2))),
                "the mean absolute error": float(np.mean(np.abs(error))),
                "the largest error": float(np.max(np.linalg.norm(error, axis=0)))}

    def body():
        answer = checked_array(call_student(rms_error, q, q_desired, forbidden=_LAWS), (), "the rms error")
        return compare(exercise, np.array(answer), np.array(expected), 1e-9 * max(1.0, expected),
                       lambda i: "the rms error", " rad", {k: np.array(v) for k, v in mistakes.items()},
                       f"{expected:.4g} rad over {q.shape[1]} samples; ")
    return run_check(exercise, "At each sample the error is a vector over the joints: square its length, average over "
                          "the samples, then take the square root.", body)


@dataclass(frozen=True)
class _Forward:
    """The student's ``accel`` in the shape :func:`irb140.simulate.fixed_step` takes (its reference loop)."""

    dof: int
    accel: Callable


def _loop_cases(rng: np.random.Generator | None) -> list:
    """(q0, qd0, law, step, steps) of the loop's checks: PD with gravity and plain PD along a path
    (the law changes with t, so the sample's time matters) at a 1 kHz-like step, and PD with gravity
    at a coarse step, where classical RK4 is about 1e-6 from the exact motion (so that another
    integrator, or RK4 with sub-steps, shows); the lesson's own, or drawn on the hidden arm."""
    _, gravity, mass_matrix, _, _ = _model_functions(rng is not None)
    kp, kd = _gains(rng)  # accelerations per radian: scaled by each joint's inertia into torques below
    if rng is None:
        starts = [(np.zeros(6), np.zeros(6)), (np.deg2rad([5.0, 10.0, -10.0, 20.0, 0.0, 30.0]), np.full(6, 0.2))]
        goal, step, steps = np.deg2rad([10.0, -20.0, 30.0, 0.0, 45.0, -10.0]), 1e-3, 120
        coarse, coarse_steps = 0.02, 30
    else:
        starts = [tuple(rng.uniform(-0.5, 0.5, (2, 6))) for _ in range(2)]
        goal = rng.uniform(-1.0, 1.0, 6)
        step, steps = round(float(rng.uniform(5e-4, 2e-3)), 5), int(rng.integers(60, 150))
        coarse, coarse_steps = round(float(rng.uniform(0.015, 0.025)), 4), int(rng.integers(20, 40))
    cases = []
    for (q0, qd0), G, h, count in zip(starts + starts[1:], (gravity, None, gravity), (step, step, coarse),
                                      (steps, steps, coarse_steps)):
        M = mass_matrix(q0)
        inertia = np.diag(M)
        # gains that stay within RK4's stability at the step: M^-1 diag(M) (its eigenvalues reach 10 on a
        # strongly coupled arm) multiplies them; h lam kd <= 1/2 and h^2 lam kp <= 1/4
        lam = float(np.max(np.linalg.eigvals(np.linalg.solve(M, np.diag(inertia))).real))
        scale = min(1.0, 0.5 / (h * lam * kd.max()), 0.25 / (h ** 2 * lam * kp.max()))
        # a 1 s move, of which the run sees the start
        law = PDLaw(joint_path([q0, goal], [1.0], check=False), scale * kp * inertia, scale * kd * inertia, G)
        cases.append((q0, qd0, law, h, count))
    return cases


def _rk4(accel, q, qd, torque, t, step):
    """One classical RK4 step; ``torque(t, q, qd)`` gives each stage's torque (a held one ignores its arguments)."""
    a1 = accel(q, qd, torque(t, q, qd))
    q2, qd2 = q + 0.5 * step * qd, qd + 0.5 * step * a1
    a2 = accel(q2, qd2, torque(t + 0.5 * step, q2, qd2))
    q3, qd3 = q + 0.5 * step * qd2, qd + 0.5 * step * a2
    a3 = accel(q3, qd3, torque(t + 0.5 * step, q3, qd3))
    q4, qd4 = q + step * qd3, qd + step * a3
    a4 = accel(q4, qd4, torque(t + step, q4, qd4))
    return q + step / 6 * (qd + 2 * qd2 + 2 * qd3 + qd4), qd + step / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


def _rk38(accel, q, qd, tau, step):
    """One step of Kutta's 3/8 rule (another fourth-order Runge-Kutta) with ``tau`` held."""
    def f(x, v):
        return v, accel(x, v, tau)
    k1 = f(q, qd)
    k2 = f(q + step / 3 * k1[0], qd + step / 3 * k1[1])
    k3 = f(q + step * (k2[0] - k1[0] / 3), qd + step * (k2[1] - k1[1] / 3))
    k4 = f(q + step * (k1[0] - k2[0] + k3[0]), qd + step * (k1[1] - k2[1] + k3[1]))
    return tuple(x + step / 8 * (a + 3 * b + 3 * c + d) for x, a, b, c, d in zip((q, qd), k1, k2, k3, k4))


def _wrong_loop(accel, q0, qd0, law, step, steps, mistake: str) -> np.ndarray:
    """Deliberately wrong loops, for the feedback: (q, qd) stacked, (2, n, steps + 1). ``"substeps N"``:
    classical RK4 in N steps per sample (``"substeps 32"``: as good as the exact motion of the held torque)."""
    q, qd = q0.copy(), qd0.copy()
    qs, qds = [q], [qd]
    for k in range(steps):
        t = k * step
        if mistake == "no hold":  # the law called at every stage, at the stage's time and state
            q, qd = _rk4(accel, q, qd, law, t, step)
        elif mistake == "explicit euler":
            q, qd = q + step * qd, qd + step * accel(q, qd, law(t, q, qd))
        elif mistake == "3/8 rule":
            q, qd = _rk38(accel, q, qd, law(t, q, qd), step)
        elif mistake.startswith("substeps"):
            tau, parts = law(t, q, qd), int(mistake.split()[1])
            for part in range(parts):
                q, qd = _rk4(accel, q, qd, lambda *_, held=tau: held, t + part * step / parts, step / parts)
        else:  # "late": the torque of the next sample's time, held
            tau = law(t + step, q, qd)
            q, qd = _rk4(accel, q, qd, lambda *_, held=tau: held, t, step)
        qs.append(q)
        qds.append(qd)
    return np.array([np.array(qs).T, np.array(qds).T])


NOT_RK4 = "a loop that is not classical RK4 (another integrator, or sub-steps): "
"""The start of the feedback's words for a loop with another integrator than one classical RK4 step per sample."""


def check_simulate_loop(simulate_loop: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 11: ``simulate_loop(accel, q0, qd0, law, step, steps)`` -> ``(q, qd)``, each (n, steps + 1):
    the fixed-step control loop of :func:`irb140.simulate.fixed_step`: at each sample t_k = k step
    the torque ``law(t_k, q_k, qd_k)`` is computed once from the sampled state and held over the
    step (a zero-order hold) while one classical RK4 step of qdd = ``accel(q, qd, tau)`` advances
    the state. One run takes a coarse step, at which classical RK4 is about 1e-6 from the exact
    motion and the tolerance is 1e-10 (:data:`TOLERANCE_LOOP`): another integrator, however
    accurate, does not pass. A correct answer's feedback says how far RK4 itself is from the exact
    motion there.

    Parameters
    ----------
    simulate_loop : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the gains, start states, goal, steps and numbers of steps from it, on another arm,
        instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_simulate_loop(None).status
    'not done'
    """
    exercise = "fixed-step control loop"
    robot, _, _, _, accel = _model_functions(rng is not None)
    forward = _Forward(robot.dof, accel)
    references, rk4_error = [], 0.0
    for q0, qd0, law, step, steps in _loop_cases(rng):
        arguments = (q0, qd0, law, step, steps)
        run = fixed_step(forward, q0, qd0, steps * step, step, law)
        euler = fixed_step(forward, q0, qd0, steps * step, step, law, method="semi-implicit-euler")
        mistakes = {
            "the torque recomputed at every RK4 stage (no zero-order hold: compute it once per sample, from the "
            "sampled state, and hold it over the step)": _wrong_loop(accel, *arguments, "no hold"),
            "semi-implicit Euler (qd first, then q with the new rate; this loop is RK4)": np.array([euler.q, euler.qd]),
            "explicit Euler (first order: q from the old rate)": _wrong_loop(accel, *arguments, "explicit euler"),
            "the torque of the next sample's time (law(t + step, ...); sample k is at t = k step)":
                _wrong_loop(accel, *arguments, "late")}
        if step > 0.01:  # where classical RK4's own error shows: the other integrators, each computed
            exact = _wrong_loop(accel, *arguments, "substeps 32")
            rk4_error = max(rk4_error, float(np.max(np.abs(exact - np.array([run.q, run.qd])))))
            mistakes.update({
                NOT_RK4 + "the exact motion of the held torque, as an adaptive integrator (solve_ivp) gives it; the "
                "loop takes one classical RK4 step per sample, whose error the check expects": exact,
                NOT_RK4 + "Kutta's 3/8 rule, another fourth-order Runge-Kutta; the loop is the classical one "
                "(weights 1, 2, 2, 1 over 6)": _wrong_loop(accel, *arguments, "3/8 rule"),
                **{f"{NOT_RK4}RK4 in {parts} steps per sample; the loop takes one step per sample":
                   _wrong_loop(accel, *arguments, f"substeps {parts}") for parts in (2, 4, 10)}})
        references.append((arguments, np.array([run.q, run.qd]), mistakes))

    def body():
        result = None
        for (q0, qd0, law, step, steps), expected, mistakes in references:
            answer = call_student(simulate_loop, accel, q0, qd0, law, step, steps, forbidden=_LOOPS)
            if not isinstance(answer, (tuple, list)) or len(answer) != 2:
                return Feedback(exercise, "not yet right", f"return the pair (q, qd), got {type(answer).__name__}")
            states = np.array([checked_array(part, (robot.dof, steps + 1), f"{name} (joints x samples)")
                               for part, name in zip(answer, ("q", "qd"))])
            def where(i, h=step):
                return f"{('q', 'qd')[i[0]]} of joint {i[1] + 1} at sample {i[2]} (t = {i[2] * h:.4g} s)"
            runs = ", ".join(f"{count} steps of {h:g} s" for _, _, _, h, count in (case for case, _, _ in references))
            result = compare(exercise, states, expected, TOLERANCE_LOOP, where, "", mistakes,
                             f"{len(references)} runs ({runs}); at the coarse step classical RK4 itself is "
                             f"{rk4_error:.1e} from the exact motion of the held torque; ")
            if not result.passed:
                return result
        return result
    return run_check(exercise, "Keep q and qd; at each sample k (t = k step) compute tau = law(t, q, qd) once, then "
                          "take one classical RK4 step (no sub-steps) with that tau held in all four stages "
                          "(a1 = accel(q, qd, tau), ...); return the state at every sample, the start first, as "
                          "(q, qd) of shape (n, steps + 1).", body)


def _model_recipes() -> dict:
    """The models' functions, built in the sandbox from the same robots (name -> (recipe, the grader's own)):
    the lesson's arm under the names the lesson gives them, the hidden tests' arm as ``hidden_...``."""
    recipes = {}
    for hidden, prefix in ((False, ""), (True, "hidden_")):
        robot, *functions = _model_functions(hidden)
        recipes.update({f"{prefix}{name}": (("model", robot, name), function)
                        for name, function in zip(("G", "M", "Cqd", "accel"), functions)})
    return recipes


EXERCISES = (
    Exercise("pd_gravity", 2, ("pd_gravity",), forbidden=_LAWS, recipes=_model_recipes,
             hidden="drawn gains, goal and states, on another arm",
             check=lambda answers, inputs, rng: check_pd_gravity(answers.get("pd_gravity"), rng=rng)),
    Exercise("computed_torque_law", 3, ("computed_torque_law",), forbidden=_LAWS, recipes=_model_recipes,
             hidden="drawn gains and states, on another arm",
             check=lambda answers, inputs, rng: check_computed_torque(answers.get("computed_torque_law"), rng=rng)),
    Exercise("rms_error", 1, ("rms_error",), forbidden=_LAWS, hidden="errors of drawn joints and samples",
             check=lambda answers, inputs, rng: check_rms_error(answers.get("rms_error"), rng=rng)),
    Exercise("simulate_loop", 3, ("simulate_loop",), forbidden=_LOOPS, recipes=_model_recipes,
             hidden="drawn gains, start states, goal, steps and numbers of steps, on another arm",
             check=lambda answers, inputs, rng: check_simulate_loop(answers.get("simulate_loop"), rng=rng)),
)
"""The checked exercises of lesson 11, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_computed_torque", "check_pd_gravity", "check_rms_error", "check_simulate_loop", "GAINS",
           "NOT_RK4", "TOLERANCE_LOOP"]
