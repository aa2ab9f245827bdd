"""redres: redundancy resolution for the 7-DOF arm of Shi et al. (Sensors 2021).

Kinematics (FK, Jacobian, manipulability), closed-form IK over the redundancy angle phi
for all 8 branches, feasible and singular phi sets, the way back from joints, and
optimisation-based planning along a trajectory -- the Rust library, from Python and numpy.
Units: mm and rad, as in the ``redres`` CLI.

>>> import numpy as np, redres
>>> arm = redres.Arm()
>>> q = arm.ik([30, 20, 10, 0, 0.6, 0.4], phi=1.0)
>>> T = arm.fk(q)
>>> bool(np.allclose(arm.fk(q), arm.pose([30, 20, 10, 0, 0.6, 0.4]), atol=1e-9))
True
"""

from ._redres import (Arm, Config, OnlineResolver, Plan, RedresError, __version__, plan,
                      plan_toml)

#: The 8 IK branches (GK1, GK2, GK3) in the library's order (the rows of ``Arm.ik_all``).
BRANCHES = Arm.branches()

__all__ = ["Arm", "Config", "OnlineResolver", "Plan", "RedresError", "BRANCHES", "plan",
           "plan_toml", "__version__"]
