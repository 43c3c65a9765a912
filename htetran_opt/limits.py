"""Size limits checked before anything large is allocated, and the helpers that check them.

Every input that would make the toolkit allocate an array or run a loop in proportion to a
number the user wrote (an image header, a map resolution, a sample rate, a seed count) is
checked against one of these bounds first and refused with a line that names the size and the
limit. Together they keep one run within a few GB of memory (README, "Errors and limits").
"""

from __future__ import annotations

import math

from htetran_opt.errors import HtetranError

#: pixels of a ROS map image (4096 x 4096), checked from the header before decoding
MAX_IMAGE_PIXELS = 4096 * 4096
#: lattice cells of a workspace grid (nx * ny), checked before the wedge mask is allocated
MAX_GRID_CELLS = 4_000_000
#: free wedges of a workspace: a plan covers at most a quarter as many tiles (25,000 tiles)
MAX_FREE_WEDGES = 100_000
#: samples of one exported trajectory file (duration x rate)
MAX_TRAJECTORY_SAMPLES = 5_000_000
#: seeds of one benchmark suite
MAX_BENCH_SEEDS = 1_000


def check_size(what: str, size: float, limit: float, *, where: str = "",
               unit: str = "", error: type[HtetranError] = HtetranError) -> None:
    """Refuse ``size`` above ``limit`` with one line naming both (raises ``error``)."""
    if not size <= limit:
        u = f" {unit}" if unit else ""
        prefix = f"{where}: " if where else ""
        raise error(f"{prefix}{what} is {size:,.0f}{u}, above the limit of "
                           f"{limit:,.0f}{u}")


def seed32(seed: int) -> int:
    """Any integer seed mapped deterministically into [0, 2**31 - 1] (CP-SAT, OR-Tools, LKH
    and torch take 31- or 32-bit seeds): seeds already in range are kept as they are."""
    seed = int(seed)
    if 0 <= seed < 2**31:
        return seed
    # fold the two's-complement bytes of any size: distinct large seeds stay distinct-ish,
    # and the same seed always gives the same value
    import hashlib

    raw = seed.to_bytes((seed.bit_length() + 8) // 8 + 1, "little", signed=True)
    return int.from_bytes(hashlib.blake2b(raw, digest_size=4).digest(), "little") & 0x7FFFFFFF


#: the slowest --speed (a fraction of the time-optimal speed): slower profiles stretch every
#: phase past what the jerk-limited planner can represent (ruckig fails below ~1e-4)
MIN_SPEED = 0.01
#: slowest drive pace (fraction of the planar limits) a plan may be given
MIN_PACE = 0.05

#: the longest time limit a solver or tiler accepts [s] (about 11.6 days); larger values
#: overflow the back-ends' millisecond clocks
MAX_TIME_LIMIT_S = 1e6


def is_pace(value) -> bool:
    """A drive pace: a real number (not a bool) in [MIN_PACE, 1]."""
    return (not isinstance(value, bool) and isinstance(value, int | float)
            and math.isfinite(value) and MIN_PACE <= value <= 1)


def check_trajectory_samples(motion, rate_hz: float) -> None:
    """Refuse to sample any region tour of ``motion`` into more than
    :data:`MAX_TRAJECTORY_SAMPLES` samples at ``rate_hz``, before any file is written."""
    for tour in motion.tours:
        duration = float(tour.trajectory.duration)
        check_size(f"the trajectory of region {tour.region} ({duration:,.0f} s at "
                   f"{rate_hz:g} Hz)", duration * rate_hz, MAX_TRAJECTORY_SAMPLES,
                   unit="samples")
