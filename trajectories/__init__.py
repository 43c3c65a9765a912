"""State-to-state motion of named degrees of freedom: plan, sample, energy, export.

DoFs, always in this order: ``x, y`` [m], ``psi`` [rad] (heading), ``h1, h2, h3`` [rad]
(hinge angles). This package knows nothing of tiles or shapes.

Typical use::

    from trajectories import Limits, Loads, PowerModel, build_trajectory, energy, export

    traj = build_trajectory(waypoints, Limits.default(), mode="blended",
                            blend_allowed=[True, False, ...])
    samples = traj.sample(100.0)                  # Samples: t, q, qd, qdd, jerk (n, 6)
    report = energy(traj, loads_per_segment, PowerModel())
    export(samples, "plan.csv", "csv", frame_id="map")

``build_trajectory(waypoints, limits=None, *, mode="sequential", blend_allowed=None,
speed=1.0, method="ruckig", loads=None, power_model=None, ocp_nodes=50, pass_through=None,
batch=True) -> Trajectory``

- ``waypoints``: (n, 6) poses. Between consecutive ones a rest-to-rest *segment* is planned.
  The heading turns the short way (the goal psi is moved by a multiple of 2 pi, so sampled psi
  is continuous); hinge targets are planned as given (the caller puts them in the servo range
  and chooses the way round).
- ``limits``: :class:`Limits` (or a mapping ``{"planar"|"heading"|"hinge": {"velocity",
  "acceleration", "jerk"}}``); None uses :meth:`Limits.default`. The planar limits bound the
  speed along the straight path, so diagonals are no faster.
- ``mode``: ``"sequential"`` = the paper's three actions in turn, each its own time-optimal
  phase: ``transformation`` (hinges, time-synchronised), ``orientation`` (heading),
  ``translation`` (straight line); every sequential segment has these three phases, a phase
  with nothing to move lasting 0 s. ``"blended"`` = one time-synchronised phase of kind
  ``blended`` moving everything at once.
- ``blend_allowed``: one bool per segment (None: all allowed); a segment whose flag is False
  is planned sequentially and its ``Segment.fallback_reason`` says so.
- ``speed`` in (0, 1]: 1 is time-optimal. With ``method="ruckig"`` every phase is stretched to
  ``T_min / speed`` (ruckig ``minimum_duration``; jerk-limited, fast). With
  ``method="ocp"`` each segment is the casadi minimum-energy solution under the duration budget
  ``max(T_min / speed, 1.01 T_min)`` (epsilon-constraint: it walks the segment's time-energy
  front and stops at the energy minimum; needs ``loads`` and uses ``power_model``; ~0.1-1 s
  per segment, for small plans). ``speed=1`` always uses ruckig's time-optimal profiles.

- ``pass_through``: one bool per inner waypoint: where True and the segments on both sides
  are pure translations along one line, the robot drives through it (:mod:`trajectories.runs`;
  either mode, ``speed=1``, ruckig only).
- ``batch``: at ``speed=1`` with ruckig, every phase's time-optimal profile is computed in
  arrays at once (:mod:`trajectories.batch`, the same closed form ruckig's profiles have; a
  phase ruckig would synchronise in time, which that closed form does not give, is still
  planned by ruckig). ``batch=False`` plans phase by phase with ruckig: the reference the batch
  path is tested against (equal to round-off, ``tests/test_traj_batch.py``).

``Trajectory``: ``q0``, ``segments`` (each ``Segment``: ``index, q_start, q_goal, mode,
requested_mode, fallback_reason, t_start, duration, min_duration, phases``; each ``Phase``:
``kind, segment, t_start, duration, min_duration, q_from, q_to, pieces, method``),
``duration``, ``phases``, ``evaluate(t) -> Samples`` (any times, vectorised),
``sample(rate_hz=100.0) -> Samples`` (``k / rate`` up to the first instant at or after the
end; the robot rests at the goal there).

``Samples``: ``t (n,), q, qd, qdd (n, 6), jerk (n, 6) | None, segment (n,), phase (n,),
phase_kinds, rate_hz``.

Energy: ``energy(trajectory_or_samples, loads, model=None, *, rate_hz=100.0) ->
EnergyReport`` (a trajectory is sampled per phase at ``rate_hz``; ``rate_hz=None`` integrates
it exactly, piece by piece in closed form, :mod:`trajectories.integrals`, ~30x faster) with
``time_s, energy_J, translation_J, transformation_J, orientation_J, idle_J, rolling_J,
inertial_J, copper_J, segment_time_s, segment_energy_J`` (and the property ``motion_J``); the
three category fields sum to ``energy_J`` and include idle energy. ``loads`` is a
:class:`Loads` (all segments) or one per segment: for each DoF group the (mass_kg, lever_m)
pairs it moves (see :mod:`trajectories.power`).

Optimal control: :func:`trajectories.ocp.solve_segment` (minimum time, or minimum energy at a
fixed ``duration`` / under a ``budget``) and :func:`trajectories.ocp.tradeoff_curve`.

Export: ``export(samples, path, format="csv"|"json"|"rosbag", *, frame_id="map")`` and
``read(path, format=None) -> (Samples, frame_id)``.

Modules, a strict stack (each imports only those before it, all at the top):
``errors, dofs, batch`` (profiles in arrays), ``integrals`` (exact piece integrals) ->
``profile`` (ruckig phases), ``sample`` (tracks, samples) -> ``runs`` (non-stop straight
runs), ``power`` (power model, loads) -> ``ocp_shooting`` (the casadi problem of phase
specs) -> ``ocp`` (segments, trade-off curve) -> ``trajectory`` (chains of segments) ->
``energy`` (the report); ``export/`` reads ``samples`` only.

Every bad input raises :class:`TrajectoryError` (a ``ValueError``) with a one-line message
naming the field, file line or segment index.
"""

from trajectories.dofs import DOF_NAMES, DOF_UNITS, AxisLimits, Limits, wrap_angle
from trajectories.energy import EnergyReport, energy
from trajectories.errors import TrajectoryError
from trajectories.export import FORMATS, export, read
from trajectories.power import Loads, PowerModel
from trajectories.profile import PHASE_KINDS
from trajectories.sample import Samples
from trajectories.trajectory import MODES, Phase, Segment, Trajectory, build_trajectory

__all__ = [
    "DOF_NAMES",
    "DOF_UNITS",
    "FORMATS",
    "MODES",
    "PHASE_KINDS",
    "AxisLimits",
    "EnergyReport",
    "Limits",
    "Loads",
    "Phase",
    "PowerModel",
    "Samples",
    "Segment",
    "Trajectory",
    "TrajectoryError",
    "build_trajectory",
    "energy",
    "export",
    "read",
    "wrap_angle",
]
