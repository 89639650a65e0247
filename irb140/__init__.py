"""irb140: the dynamics of the ABB IRB 140 arm, derived symbolically and simulated (a teaching package).

Modules, in the order the lessons use them: ``models``, ``kinematics``, ``rnea``, ``derive``,
``codegen``, ``cache``; the command line is ``python -m irb140``.
"""

__version__ = "0.1.0"
