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
    """One point of :func:`paper_figure_search`: the arm, payload (kg) and speed factor, the three
    figures it gives (N m, W, J), its fastest joint (rad/s) and the rms relative difference to the
    paper's figures."""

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
    """Figs. 5-7's three numbers (peak joint-2 torque, peak total power, drawn energy) for every
    robot x point payload at the flange x speed factor (the path's segments ``speed`` times
    faster), best match to ``targets`` (default :data:`PAPER_FIGURES`) first.

    The path defaults to the demo path; its waypoints are kept, so every robot moves through the
    same joint angles (which for parameter sets with other DH frames are other poses). A speed
    factor s scales qd by s and qdd by s^2; ``peak_joint_speed`` says whether the real arm could
    move that fast (its axes reach 200-450 deg/s).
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
