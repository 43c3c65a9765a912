"""The robot model: lattice geometry and hinge rule, the five morphologies, the robot
description, the paper's tables and the energy model (cost weight).

Modules: ``lattice`` (wedges, vertices, placements, the hinge rule), ``morphology`` (hinge
angles, servo values, the kinematic shape-change model), ``paper_tables`` (Tables 1-2),
``robot`` (robot.toml), ``energy`` (the cost matrix). May import ``htetran_opt.errors`` only
(``energy`` takes :class:`htetran_opt.tiling.waypoints.Tiles` as data, without importing it).
"""
