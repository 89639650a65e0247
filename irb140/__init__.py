"""irb140: the dynamics of the ABB IRB 140 arm, derived symbolically and simulated (a teaching package).

Modules, in the order the lessons use them: ``models`` (robots as validated values),
``kinematics`` (DH transforms, forward kinematics), ``rnea`` (recursive Newton-Euler, eqs. 14-22),
``derive`` (Algorithm 1: M, C qd, G as a task list), ``parallel`` (the same tasks on ipyparallel
engines: parfor and MPI), ``codegen`` (numeric NumPy and C functions), ``cache`` (model files),
``trajectory``, ``simulate`` (torque, power, energy; forward dynamics), ``plots``, ``viz``
(meshcat), ``verify`` (physics checks), ``bench``, ``files``; the command line is
``python -m irb140``.
"""

__version__ = "0.1.0"
