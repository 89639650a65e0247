"""Which arm, payload and speed could have produced the paper's Figs. 5-7 (the study behind lesson 10).

The paper gives neither its trajectory nor its payload; :func:`paper_figure_search` runs the
simulation of :mod:`irb140.simulate` over arms x payloads x speeds and ranks them by how close
their three headline numbers come to :data:`irb140.arms.PAPER_FIGURES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arms import PAPER_FIGURES
from ..robot import payload, with_payload
from ..simulate import inverse_dynamics, RneaTorques
from ..trajectory import demo_path, joint_path, JointPath


@dataclass(frozen=True)
class FigureMatch:
    """One point of :func:`paper_figure_search`.

    Parameters
    ----------
    robot : str
        The arm's name.
    payload_kg : float
        The point payload at the flange (kg).
    speed : float
        The speed factor of the path.
    peak_tau2 : float
        The peak joint-2 torque (N m, Fig. 5).
    peak_power : float
        The peak total power (W, Fig. 6).
    drawn_energy : float
        The energy drawn (J, Fig. 7).
    peak_joint_speed : float
        Its fastest joint (rad/s).
    error : float
        The rms relative difference to the paper's figures.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> match = paper_figure_search([datasheet()], payload_masses=(0.0,), speeds=(1.0,), rate=20.0)[0]
    >>> match.payload_kg, match.speed
    (0.0, 1.0)
    """

    robot: str
    payload_kg: float
    speed: float
    peak_tau2: float
    peak_power: float
    drawn_energy: float
    peak_joint_speed: float
    error: float


def paper_figure_search(robots, payload_masses=(0.0, 2.0, 4.0, 6.0), speeds=(0.5, 1.0, 1.5, 2.0),
                        path: JointPath | None = None, rate: float = 100.0,
                        targets: dict | None = None) -> list[FigureMatch]:
    """Figs. 5-7's three numbers for every robot, point payload and speed factor, best match first.

    The numbers are the peak joint-2 torque, the peak total power and the drawn energy. The path
    defaults to the demo path; its waypoints are kept, so every robot moves through the same joint
    angles (which for parameter sets with other DH frames are other poses). A speed factor s scales
    qd by s and qdd by s^2; ``peak_joint_speed`` says whether the real arm could move that fast
    (its axes reach 200-450 deg/s).

    Parameters
    ----------
    robots : sequence of Robot
        The parameter sets to try.
    payload_masses : sequence of float
        Point payloads at the flange (kg).
    speeds : sequence of float
        Speed factors (the path's segments ``speed`` times faster).
    path : JointPath, optional
        Default the demo path.
    rate : float
        Samples per second.
    targets : dict, optional
        Default :data:`irb140.arms.PAPER_FIGURES`.

    Returns
    -------
    list of FigureMatch
        Sorted by ``error``.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> matches = paper_figure_search([datasheet()], payload_masses=(0.0, 6.0), speeds=(1.0,), rate=20.0)
    >>> matches[0].error <= matches[1].error
    True
    """
    targets = dict(PAPER_FIGURES if targets is None else targets)
    base = path or demo_path()
    trajectories = {speed: joint_path(base.waypoints, base.durations / speed, base.profile, base.blend,
                                      check=False).sample(rate=rate) for speed in speeds}
    rows = []
    for robot in robots:
        for mass in payload_masses:
            loaded = robot if mass == 0 else with_payload(robot, payload(mass))
            for speed, trajectory in trajectories.items():
                result = inverse_dynamics(RneaTorques(loaded), trajectory)
                figures = {"peak_tau2": result.peak("tau", 1), "peak_power": result.peak("total_power"),
                           "drawn_energy": float(result.drawn_energy[-1])}
                error = float(np.sqrt(np.mean([((figures[k] - v) / v) ** 2 for k, v in targets.items()])))
                rows.append(FigureMatch(robot.name, float(mass), float(speed), **figures,
                                        peak_joint_speed=result.peak("qd"), error=error))
    return sorted(rows, key=lambda row: row.error)


__all__ = ["FigureMatch", "paper_figure_search"]
