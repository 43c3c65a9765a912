"""Planning: from tiles to ordered tours — travel around obstacles, costs, pose choice, the
pipeline :func:`~htetran_opt.planning.pipeline.plan`.

Modules: ``params`` (:class:`~htetran_opt.planning.params.PlanParams`, every choice of a plan
and the allowed values of each), ``move_costs`` (whole-body moves for the solver: planned
costs of near pairs, lower bounds of far ones, unreachable tiles), ``travel`` (the older
anchor-point wedge graph and its helpers), ``sparse_costs`` (candidate-list problems for
large regions), ``poses`` (configuration choice), ``pipeline`` (map -> tiling -> costs -> tour).
May import ``solvers``, ``htetran_opt.maps``, ``htetran_opt.model``, ``htetran_opt.tiling`` and
``htetran_opt.motion`` (the move planner)
(``params`` also reads the mode and format names of ``trajectories``).
"""
