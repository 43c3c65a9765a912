"""The one exception family of the trajectories package."""


class TrajectoryError(ValueError):
    """Bad input or a failed plan; the message names the field or segment index."""
