"""The drive pace a plan's objective chooses: how fast the robot drives between tiles.

The time-optimal drive at the robot's full planar limits is the fastest, not the cheapest:
a slower pace (velocity x p, acceleration x p^2, jerk x p^3, the same profile slowed by 1 / p)
spends less on accelerating the robot and on the drive motors' copper loss of that
acceleration, more on the copper loss of rolling resistance over the longer time. Measured on
scenario1 (weighted:0.25 plan, sequential): motion energy 126.8 J at full pace, 115.7 J at
0.45, rising again below (rolling copper loss); the time doubles. Turns and shape changes keep
their limits: slowing them only adds servo holding power.

So ``energy`` and ``weighted:W`` choose the pace that minimises their value as driven (the
plan's tours, sequential trajectory with non-stop runs, exact motion energy), on
:data:`PACES` and then to 0.01 around the best; ``time`` and ``cost-weight`` drive at full
pace. The tour is searched at full pace (its closed-form prices); the pace is chosen on it.
Idle power is not part of ``energy`` (its definition), so an energy plan trades a long drive
for a little motion energy; ``weighted:W`` values the time too.
"""

from __future__ import annotations

import numpy as np

from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.objectives import COST_WEIGHT, combine

#: The coarse grid of paces an objective compares (fractions of the planar limits).
PACES = tuple(round(1.0 - 0.05 * k, 2) for k in range(17))  # 1.00, 0.95, ..., 0.20
#: Step of the fine search around the best pace of the grid.
FINE_STEP = 0.01


def pace_values(plan, objective: str, paces) -> np.ndarray:
    """The objective's value of ``plan`` driven at each pace (sequential, exact energy)."""
    from htetran_opt.motion.assemble import build_motion, plan_vias
    from htetran_opt.motion.kinematics import tile_poses

    pricing = MovePricing.of(plan.robot)  # full-pace units: the weights mean the same at every pace
    q = tile_poses(plan.tiles, plan.robot)
    tours = [(t.region, t.order) for t in plan.tours]
    vias = plan_vias(plan)
    out = []
    for p in paces:
        tot = build_motion(q, plan.tiles.morph, tours, plan.robot, closed=plan.closed,
                           vias=vias, energy_rate_hz=None, pace=float(p)).totals()
        out.append(float(combine(objective, pricing, tot.report.time_s, tot.motion_energy_J)))
    return np.array(out)


def choose_pace(plan, objective: str) -> float:
    """The pace ``objective`` drives ``plan``'s tours at: 1 for ``time`` and ``cost-weight``,
    else the best of :data:`PACES`, refined in steps of :data:`FINE_STEP` around it (the
    faster of equal values)."""
    if objective in (COST_WEIGHT, "time") or not any(len(t.order) > 1 for t in plan.tours):
        return 1.0
    coarse = np.array(PACES)
    vals = pace_values(plan, objective, coarse)
    best = float(coarse[int(np.argmin(vals))])  # argmin takes the first: the faster on ties
    lo, hi = max(best - 0.04, PACES[-1]), min(best + 0.04, 1.0)
    fine = np.round(np.arange(hi, lo - 1e-9, -FINE_STEP), 2)
    fine = fine[fine != best]  # valued on the coarse grid already
    fine_vals = pace_values(plan, objective, fine)
    k = int(np.argmin(fine_vals))
    return float(fine[k]) if fine_vals[k] < vals.min() else best
