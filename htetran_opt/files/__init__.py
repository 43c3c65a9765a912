"""Files: plan.json written and read in one place (``planfile`` for the plan, ``motion_doc``
for its trajectory section and for motions rebuilt from it), output folders written all or
nothing (``outdir``), plan pictures (``render``), trajectory file writers
(``trajectory_files``).

May import every other ``htetran_opt`` package except ``cli`` and ``bench``.
"""
