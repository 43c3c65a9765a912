"""Motion: a plan's tours as timed trajectories of the base and the hinges.

Modules: ``kinematics`` (robot -> limits, power model, poses, per-segment loads), ``footprint``
(block triangles of a pose, the swept-footprint check), ``sweep`` (swept wedges of the parts of
a move, blocked-wedge checks, clearance), ``primitives`` (the configuration lattice's motion
primitives and their tabled sweeps), ``moves`` (collision-free moves between placements: the
configuration graph, bounded lattice searches, pricing), ``direct`` (the two direct motions,
checked by look-up and one drive), ``parts`` (a move's parts and segments), ``clearance``
(a move's distance from the obstacles, tabled per primitive), ``audit`` (the independent
whole-body collision check of timed trajectories), ``assemble`` (the trajectories of a plan,
their segment records and report).
May import ``trajectories``, ``htetran_opt.model`` and ``htetran_opt.errors``; plan.json is
read and written in :mod:`htetran_opt.files`.
"""

from htetran_opt.motion.assemble import (
    ENERGY_RATE_HZ,
    MODES,
    Motion,
    MotionTotals,
    SegmentRecord,
    TourMotion,
    build_motion,
    export_names,
    plan_motion,
    plan_vias,
)
from htetran_opt.motion.footprint import (
    CONTACT_TOL_M,
    Footprint,
    Hit,
    blend_hits,
    block_vertices,
    max_point_acceleration,
    wedge_vertices,
)
from htetran_opt.motion.kinematics import (
    heading_levers,
    hinge_swings,
    poses,
    robot_limits,
    robot_power_model,
    segment_loads,
    tile_poses,
)

__all__ = [
    "CONTACT_TOL_M", "ENERGY_RATE_HZ", "MODES", "Footprint", "Hit", "Motion", "MotionTotals",
    "SegmentRecord", "TourMotion",
    "blend_hits", "block_vertices", "build_motion", "export_names", "heading_levers",
    "hinge_swings", "max_point_acceleration", "plan_motion", "plan_vias", "poses",
    "robot_limits", "robot_power_model", "segment_loads", "tile_poses", "wedge_vertices",
]
