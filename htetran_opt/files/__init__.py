"""Files: plan.json written and read in one place (``planfile`` for the plan, ``motion_doc``
for its trajectory section and for motions rebuilt from it, ``move_records`` for its typed
per-move records, ``plan_check`` for the checks of a plan document before export, ``frames``
for lattice -> map frame at the output), output folders written all or nothing (``outdir``),
plan pictures (``render``) and the animation (``animate``), trajectory file writers
(``trajectory_files``), the ROS side (``ros_files``: bags and the mission file as writers;
``ros_scene``: the bag's map and markers; ``mission``: mission.yaml's steps).

May import every other ``htetran_opt`` package except ``cli`` and ``bench``.
"""
