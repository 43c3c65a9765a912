"""The ROS side of a plan's files: one bag folder per region tour and the mission file, as
writers for ``outdir.write_all``.

A bag holds the region tour's trajectory sampled at the export rate and closed at exactly its
end (``trajectories.export.rosbag.bag_samples``), with the plan's map and markers (every tile,
the route as driven: the trajectory's own x, y) latched; names, frames, topics, hinge zero
offsets and storage come from the robot's ``[ros]`` section, the storage overridable
(``--bag-storage``).
"""

from __future__ import annotations

from collections.abc import Callable

from htetran_opt.errors import HtetranError

BAG_STORAGES = ("mcap", "sqlite3")


def check_storage(storage: str | None, flag: str = "--bag-storage") -> str | None:
    if storage is not None and storage not in BAG_STORAGES:
        raise HtetranError(f"{flag}: unknown storage {storage!r} "
                           f"(expected one of {', '.join(BAG_STORAGES)})")
    return storage


def bag_writer(motion, i: int, rate_hz: float, doc: Callable[[], dict] | None, ros,
               storage: str | None = None, *, frame=None) -> Callable:
    """Writer of the bag of region tour ``i``; ``doc()`` returns the plan document (called when
    the file is written, so that the plan's own writers may build it later; None: no map or
    tiles, only the route); ``frame``: the lattice frame (:mod:`htetran_opt.files.frames`),
    the samples are written in the map frame."""
    from htetran_opt.files.frames import samples as to_map
    from htetran_opt.files.ros_scene import scene
    from trajectories.export import Scene, export
    from trajectories.export.rosbag import bag_samples

    def write(path):
        tour = motion.tours[i]
        samples = bag_samples(tour.trajectory, rate_hz)
        if frame is not None:
            samples = to_map(samples, frame)
        sc = (scene(doc(), samples.q[:, :2], region_order=tour.tiles) if doc is not None
              else Scene())
        export(samples, path, "rosbag", ros=ros.config(storage), scene=sc)

    return write


def mission_writer(motion, doc: Callable[[], dict], ros, frame=None) -> Callable:
    from htetran_opt.files.mission import write_mission

    return lambda path: write_mission(path, doc(), motion, ros, frame=frame)
