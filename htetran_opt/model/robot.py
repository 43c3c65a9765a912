"""The robot description: geometry, masses, hinge ranges, turning lengths, limits, power.

Loaded from a TOML file whose keys all have documented defaults (``data/robot.toml``).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from htetran_opt.errors import RobotConfigError
from htetran_opt.model.ros_names import RosNames, ros_names

_SECTIONS = {
    "geometry": ("leg_m",),
    "mass": ("blocks_kg",),
    "hinges": ("h1_range_deg", "h2_range_deg", "h3_range_deg"),
    "paper_profile": ("l1_m", "l2_m"),
    "limits": (
        "planar_v_mps", "planar_a_mps2", "planar_j_mps3",
        "heading_w_radps", "heading_a_radps2", "heading_j_radps3",
        "hinge_w_radps", "hinge_a_radps2", "hinge_j_radps3",
    ),
    "power": ("rolling_mu", "gravity_mps2", "idle_W", "copper_loss_W_per_N2",
              "drive_efficiency", "turn_mu", "servo_friction_mu", "servo_efficiency",
              "servo_copper_W_per_Nm2", "servo_hold_W"),
}
#: [power] keys that are fractions in (0, 1]; the others of [power] (but gravity) may be 0.
_EFFICIENCIES = ("drive_efficiency", "servo_efficiency")
#: the supported range of each number (inclusive): values outside would make trajectories of
#: unbounded length or sample count (a limit of 1e-12), or a lattice of absurd size
_RANGES = {
    "leg_m": (0.01, 10.0), "blocks_kg": (1e-3, 1e3), "l1_m": (0.0, 10.0), "l2_m": (0.0, 10.0),
    "planar_v_mps": (0.01, 100.0), "planar_a_mps2": (0.01, 1e3), "planar_j_mps3": (0.01, 1e5),
    "heading_w_radps": (0.01, 100.0), "heading_a_radps2": (0.01, 1e3),
    "heading_j_radps3": (0.01, 1e5), "hinge_w_radps": (0.01, 100.0),
    "hinge_a_radps2": (0.01, 1e3), "hinge_j_radps3": (0.01, 1e5),
    "rolling_mu": (0.0, 10.0), "gravity_mps2": (0.1, 100.0), "idle_W": (0.0, 1e4),
    "copper_loss_W_per_N2": (0.0, 1e3), "turn_mu": (0.0, 10.0), "servo_friction_mu": (0.0, 10.0),
    "servo_copper_W_per_Nm2": (0.0, 1e3), "servo_hold_W": (0.0, 1e4),
}


@dataclass(frozen=True)
class Robot:
    leg_m: float
    blocks_kg: tuple[float, float, float, float]
    h1_range_deg: tuple[float, float]
    h2_range_deg: tuple[float, float]
    h3_range_deg: tuple[float, float]
    l1_m: float
    l2_m: float
    planar_v_mps: float
    planar_a_mps2: float
    planar_j_mps3: float
    heading_w_radps: float
    heading_a_radps2: float
    heading_j_radps3: float
    hinge_w_radps: float
    hinge_a_radps2: float
    hinge_j_radps3: float
    rolling_mu: float
    gravity_mps2: float
    idle_W: float
    copper_loss_W_per_N2: float
    drive_efficiency: float
    turn_mu: float
    servo_friction_mu: float
    servo_efficiency: float
    servo_copper_W_per_Nm2: float
    servo_hold_W: float
    #: [ros]: joint names, frames, topics, hinge zero offsets of the ROS 2 export
    ros: RosNames = field(default_factory=RosNames)

    @property
    def cell_size_m(self) -> float:
        return self.leg_m * math.sqrt(2.0)

    @property
    def total_mass_kg(self) -> float:
        return float(sum(self.blocks_kg))

    @property
    def hinge_ranges_deg(self) -> tuple[tuple[float, float], ...]:
        return (self.h1_range_deg, self.h2_range_deg, self.h3_range_deg)


def _read_toml(path: Path | None) -> tuple[dict, str]:
    if path is None:
        text = resources.files("htetran_opt").joinpath("data/robot.toml").read_text()
        where = "built-in robot.toml"
    else:
        try:
            data = Path(path).read_bytes()
        except OSError as exc:
            raise RobotConfigError(f"{path}: cannot read robot file ({exc.strerror})") from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RobotConfigError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                                   f"offset {exc.start})") from None
        where = str(path)
    try:
        return tomllib.loads(text), where
    except tomllib.TOMLDecodeError as exc:
        raise RobotConfigError(f"{where}: not valid TOML ({exc})") from None


def _number(where: str, key: str, value, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise RobotConfigError(f"{where}: {key} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise RobotConfigError(f"{where}: {key} must be > 0, got {value!r}")
    if value < 0:
        raise RobotConfigError(f"{where}: {key} must be >= 0, got {value!r}")
    return float(value)


def _check(where: str, raw: dict) -> dict:
    out = {}
    for key, value in raw.items():
        if key == "blocks_kg":
            if not isinstance(value, list) or len(value) != 4:
                raise RobotConfigError(f"{where}: mass.blocks_kg must be a list of 4 masses")
            out[key] = tuple(_number(where, f"mass.blocks_kg[{i}]", v) for i, v in enumerate(value))
        elif key.endswith("_range_deg"):
            if not isinstance(value, list) or len(value) != 2:
                raise RobotConfigError(f"{where}: hinges.{key} must be [low, high] in degrees")
            lo, hi = (_number(where, f"hinges.{key}", v, positive=False) for v in value)
            if not lo < hi or hi - lo > 360:
                raise RobotConfigError(
                    f"{where}: hinges.{key} must satisfy low < high <= low + 360, got {value}"
                )
            out[key] = (lo, hi)
        elif key in _EFFICIENCIES:
            out[key] = _number(where, f"power.{key}", value)
            if out[key] > 1.0:
                raise RobotConfigError(f"{where}: power.{key} must be in (0, 1], got {value!r}")
        elif key in _SECTIONS["power"] and key != "gravity_mps2":
            out[key] = _number(where, f"power.{key}", value, positive=False)
        else:
            out[key] = _number(where, key, value)
    for key, (lo, hi) in _RANGES.items():
        for v in (out[key] if key == "blocks_kg" else (out.get(key),)):
            if v is not None and not lo <= v <= hi:
                raise RobotConfigError(f"{where}: {key} = {v:g} is outside the supported "
                                       f"range [{lo:g}, {hi:g}]")
    return out


def load_robot(path: str | Path | None = None) -> Robot:
    """Read a robot description; keys a user file leaves out take the built-in defaults."""
    defaults, _ = _read_toml(None)
    user, where = _read_toml(Path(path) if path is not None else None)
    merged: dict = {}
    for section, keys in _SECTIONS.items():
        for key in keys:
            merged[key] = defaults[section][key]
    for section, table in user.items():
        if section == "ros":  # names, not numbers: checked in htetran_opt.model.ros_names
            continue
        if section not in _SECTIONS:
            raise RobotConfigError(
                f"{where}: unknown section [{section}] "
                f"(expected one of {', '.join(_SECTIONS)}, ros)"
            )
        if not isinstance(table, dict):
            raise RobotConfigError(f"{where}: [{section}] must be a table")
        for key, value in table.items():
            if key not in _SECTIONS[section]:
                raise RobotConfigError(
                    f"{where}: unknown key {section}.{key} "
                    f"(expected one of {', '.join(_SECTIONS[section])})"
                )
            merged[key] = value
    robot = Robot(**_check(where, merged),
                  ros=ros_names(where, defaults.get("ros"), user.get("ros")))
    _check_hinges_fit(where, robot)
    return robot


def _check_hinges_fit(where: str, robot: Robot) -> None:
    from htetran_opt.model.morphology import HINGE_ANGLES_DEG

    for shape, angles in HINGE_ANGLES_DEG.items():
        for i, angle in enumerate(angles):
            lo, hi = robot.hinge_ranges_deg[i]
            if not any(lo <= angle + 360 * k <= hi for k in (-1, 0, 1)):
                raise RobotConfigError(
                    f"{where}: hinges.h{i + 1}_range_deg {list(robot.hinge_ranges_deg[i])} "
                    f"cannot reach {angle} deg, which the {shape} needs"
                )


ROBOT_FIELDS = tuple(f.name for f in fields(Robot))
