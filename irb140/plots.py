"""Matplotlib figures for the lessons and the demo (every plot titled, axes labelled with units)."""

from __future__ import annotations

import numpy as np

from .kinematics import forward_kinematics
from .models import Robot


def plot_robot(robot: Robot, q, ax=None, color="tab:blue", label=None, triads: bool = True, triad_length=0.05):
    """A stick figure of ``robot`` at pose ``q`` on a 3-D axis: frame origins joined by links,
    with each frame's x (red), y (green), z (blue) axes. Returns the axis."""
    import matplotlib.pyplot as plt

    if ax is None:
        ax = plt.figure(figsize=(5, 5)).add_subplot(projection="3d")
    frames = forward_kinematics(robot, np.asarray(q, dtype=float))
    origins = frames[:, :3, 3]
    ax.plot(origins[:, 0], origins[:, 1], origins[:, 2], "-o", color=color, lw=3, ms=4, label=label or robot.name)
    if triads:
        for frame in frames:
            for axis, axis_color in zip(range(3), ("red", "green", "blue")):
                end = frame[:3, 3] + triad_length * frame[:3, axis]
                ax.plot(*np.vstack([frame[:3, 3], end]).T, color=axis_color, lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"{robot.name} at q = {np.round(np.asarray(q, dtype=float), 2).tolist()} rad")
    _equal_axes(ax)
    return ax


def _equal_axes(ax):
    limits = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    centre, radius = limits.mean(axis=1), 0.5 * np.max(limits[:, 1] - limits[:, 0])
    ax.set_xlim3d(centre[0] - radius, centre[0] + radius)
    ax.set_ylim3d(centre[1] - radius, centre[1] + radius)
    ax.set_zlim3d(max(0.0, centre[2] - radius), max(0.0, centre[2] - radius) + 2 * radius)
