"""One small exception hierarchy: every user mistake is an ``HtetranError``.

The CLI turns these into a one-line message and exit code 2. The solver and trajectory
packages keep their own roots (they do not import this package); the CLI catches those too.
"""


class HtetranError(Exception):
    """Root of every error caused by bad input or an impossible request."""


class MapError(HtetranError):
    """A workspace map file or array is malformed."""


class RobotConfigError(HtetranError):
    """A robot description file holds a missing, wrong or out-of-range value."""


class TilingError(HtetranError):
    """A tiling could not be found or a tiling failed its check."""


class PlanFileError(HtetranError):
    """A plan JSON file is malformed."""
