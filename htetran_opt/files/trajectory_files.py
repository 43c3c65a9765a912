"""Trajectory files of a motion: one writer per region tour and format, for ``outdir.write_all``.

Formats are :data:`trajectories.FORMATS`; names come from
:func:`htetran_opt.motion.assemble.export_names` (``trajectory.<ext>`` for the first, largest
region tour, ``trajectory_region<R>.<ext>`` for the others).
"""

from __future__ import annotations

import trajectories as tj
from htetran_opt.limits import check_trajectory_samples
from htetran_opt.motion.assemble import export_names


def export_writers(motion, formats: list[str], rate_hz: float, frame_id: str = "map",
                   frame=None, *, doc=None, ros=None, bag_storage: str | None = None) -> dict:
    """``{file name: writer(path)}`` for every region tour and format (samples made once).

    ``frame``: the plan's lattice frame ``(origin, yaw)`` (:mod:`htetran_opt.files.frames`);
    the samples' base pose x, y, psi is written in the map frame.

    ``rosbag`` (:mod:`htetran_opt.files.ros_files`): a bag folder per region tour with the
    plan's map and markers from ``doc`` (the plan document, or a callable returning it when the
    file is written), named by ``ros`` (the robot's ``[ros]`` names; default names without),
    in ``bag_storage`` (default the names' storage), and ``mission.yaml`` when ``doc`` is
    given."""
    from htetran_opt.files.frames import samples as to_map

    check_trajectory_samples(motion, rate_hz)  # before anything is sampled or written
    cache: dict[int, object] = {}

    def samples(i: int):
        if i not in cache:
            s = motion.tours[i].trajectory.sample(rate_hz)
            cache[i] = s if frame is None else to_map(s, frame)
        return cache[i]

    writers = {}
    for fmt in formats:
        for i, name in enumerate(export_names(motion, fmt)):
            if fmt == "rosbag":
                writers[name] = _bag(motion, i, rate_hz, frame, doc, ros, bag_storage)
                continue
            writers[name] = (lambda p, i=i, fmt=fmt:
                             tj.export(samples(i), p, fmt, frame_id=frame_id))
    if "rosbag" in formats and doc is not None:
        from htetran_opt.files.ros_files import mission_writer

        (name,) = export_names(motion, "mission")
        writers[name] = mission_writer(motion, _getter(doc), _names(ros), frame)
    return writers


def _getter(doc):
    return doc if callable(doc) else (lambda: doc)


def _names(ros):
    from htetran_opt.model.ros_names import RosNames

    return ros if ros is not None else RosNames()


def _bag(motion, i, rate_hz, frame, doc, ros, storage):
    from htetran_opt.files.ros_files import bag_writer

    return bag_writer(motion, i, rate_hz, None if doc is None else _getter(doc), _names(ros),
                      storage, frame=frame)
