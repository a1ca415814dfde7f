"""Full optimisation (the paper's Algorithm 2, level 2): given the skeleton a_1..a_K, one
mixed-integer program over all keyframes that minimises the total end-effector displacement.

The units, in the order the driver uses them:

- :mod:`.slots`: which keyframes are variables (table placements the goal does not fix, pull stops)
  and the keyframe chain written in them (every keyframe is fixed or exactly one slot's position);
- :mod:`.domains`: exact domain reduction, boxes from an incumbent's length and detour grids;
- :mod:`.milp`: the program (placement rules as big-M disjunctions, facet-approximated norms in the
  objective) over a backend of :mod:`dlgp_planner.mip_backends`;
- :mod:`.group_cuts`: lower bounds of one or two slots' steps from programs of those slots alone,
  cuts that let the LP relaxation see slots competing for the same free space;
- :mod:`.optimizer`: :func:`full_optimization`, phases (trust region, probe, global with pair cuts)
  whose results the validator replays; the DTS plan is kept unless the result is valid and not longer;
  :class:`AnytimeFullOptimization` runs the same in a thread, its best plan readable at any time.

The objective is the spec's metric sum_t |k_{t+1} - k_t| with every norm replaced by its ``facets``
-facet outer polygon (32 by default; a MILP for every backend), which underestimates it by at most a
factor cos(pi / facets); the reported ``ee_displacement`` is always the exact metric of the returned
plan. ``facets`` = 0 writes exact second-order cones (SCIP and Gurobi only).
"""

from dlgp_planner.full_optimization.domains import COARSE_GRID_STEP, GRID_STEP, Box
from dlgp_planner.full_optimization.optimizer import (
    TRUST_RADIUS,
    AnytimeFullOptimization,
    FullOptResult,
    Incumbent,
    full_optimization,
)

__all__ = [
    "COARSE_GRID_STEP",
    "GRID_STEP",
    "TRUST_RADIUS",
    "AnytimeFullOptimization",
    "Box",
    "FullOptResult",
    "Incumbent",
    "full_optimization",
]
