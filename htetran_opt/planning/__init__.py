"""Planning: from tiles to ordered tours — travel around obstacles, costs, pose choice, the
pipeline :func:`~htetran_opt.planning.pipeline.plan`.

Modules: ``params`` (:class:`~htetran_opt.planning.params.PlanParams`, every choice of a plan
and the allowed values of each), ``travel`` (wedge graph, routed moves), ``sparse_costs`` (candidate-list problems for
large regions), ``poses`` (configuration choice), ``pipeline`` (map -> tiling -> costs -> tour).
May import ``solvers``, ``htetran_opt.maps``, ``htetran_opt.model`` and ``htetran_opt.tiling``
(``params`` also reads the mode and format names of ``trajectories``).
"""
