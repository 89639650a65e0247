"""irb140: the dynamics of the ABB IRB 140 arm, derived symbolically and simulated (a teaching package).

The names a user types first are here, loaded when first used (``import irb140`` stays quick)::

    >>> import irb140
    >>> model = irb140.derive(irb140.planar_2link())
    >>> model.G.shape
    (2, 1)

The modules, in the order the lessons use them:

- the robot: ``robot`` (the validated value: DH rows, masses, inertias, limits; payloads; symbolic
  parameters), ``arms`` (the IRB 140 as the paper and the published sets give it, the Panda, the
  planar arm, random chains), ``urdf`` (any revolute arm from a URDF file, every robot out as one);
- kinematics and dynamics: ``kinematics`` (DH transforms, frames, Jacobians), ``rnea`` (the
  recursive Newton-Euler algorithm, eqs. 14-22), ``ring`` (the polynomial ring of the canonical
  form), ``drives`` (rotor inertia and friction), ``lagrange`` (an independent route: Euler-Lagrange);
- the derivation: ``tasks`` (Algorithm 1 as a list of independent tasks), ``parallel`` (the same
  tasks on ipyparallel engines: parfor, Algorithm 3, and MPI, Algorithm 2), ``derivation`` (the
  front door: :func:`derive`), ``dynamics_model`` (the derived M, C qd, G), ``cache`` (model files);
- using the model: ``codegen`` (numeric NumPy and C functions), ``verify`` (physics checks),
  ``trajectory``, ``simulate`` (torque, power, energy; forward dynamics), ``regressor`` and
  ``identification`` (parameters from measured torques), ``plots``, ``viz`` (meshcat);
- the course: ``exercises`` (a checker module per lesson on a shared ``feedback`` module);
- the study: ``study`` (benchmarks, measurements, reports, the paper's figures);
- plumbing: ``files``, ``symbols``, ``processes`` (what the package starts, and stopping it),
  ``native`` (C builds, identity checks, loading), ``progress`` (tqdm bars);
- the command line: ``irb140 ...`` or ``python -m irb140 ...``.
"""

import importlib

__version__ = "0.1.0"  # the one version source: pyproject.toml reads it, CITATION.cff is checked against it

# name -> the module it lives in
_FRONT_DOOR = {
    "paper": "arms", "datasheet": "arms", "arte": "arms", "rtb_irb140": "arms", "gazebo_irb140": "arms",
    "panda": "arms", "planar_2link": "arms", "random_chain": "arms",
    "Robot": "robot", "robot_from_rows": "robot", "payload": "robot", "with_payload": "robot",
    "robot_from_urdf": "urdf", "to_urdf": "urdf",
    "forward_kinematics": "kinematics",
    "derive": "derivation", "DynamicsModel": "dynamics_model",
    "load_or_derive": "cache", "load_model": "cache", "save_model": "cache",
    "check_model": "verify",
    "demo_trajectory": "trajectory", "joint_path": "trajectory",
    "inverse_dynamics": "simulate", "forward_dynamics": "simulate",
    "Cluster": "parallel", "local_cluster": "parallel", "mpi_cluster": "parallel",
    "Viewer": "viz",
}

__all__ = ["__version__", *_FRONT_DOOR]


def __getattr__(name: str):
    """Load a front-door name from its module the first time it is used (PEP 562)."""
    if name in _FRONT_DOOR:
        value = getattr(importlib.import_module(f".{_FRONT_DOOR[name]}", __name__), name)
        globals()[name] = value  # later uses are plain attribute reads
        return value
    raise AttributeError(f"module 'irb140' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_FRONT_DOOR))
