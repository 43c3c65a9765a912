"""Fit the power model's free coefficients to the paper's Table 4 and print fit and residuals.

The paper's testbed tours (zigzag, spiral, ACO, RL) report the motion energy of each tour split
into translation, shape change and turning (Table 4; idle power is plainly not in it: 51-63 J
over 1,212-1,683 s). Our `testbed` map is smaller than the paper's, so each paper tour is
scaled to ours by the ratio of the tours' cost weights (the paper's energy model, which both
report): target = paper J x our cost weight / paper cost weight. The paper's robot drove about
ten times slower (1,212-1,683 s per tour) and its energies are measured on another machine, so
absolute joules do not carry over: the fit has one free overall scale ``s`` (our J per paper
J) besides the model's free coefficients turn_mu (turning) and servo_friction_mu (shape
change), fitted by least squares on the relative residuals ``pred / (s target) - 1`` of the 12
targets. rolling_mu and the other power values of robot.toml are held as stated (the
physical anchor of the absolute level). The energies come from the trajectories the toolkit
exports (sequential mode, sampled integration at 100 Hz), not from the closed form.

    python benchmarks/bench_calibrate.py [--map testbed] [--seed 0] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

import htetran_opt as ht
import trajectories as tj
from htetran_opt.bench import measure
from htetran_opt.bench.measure import recorded_command
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.kinematics import robot_power_model

# Table 4 of the paper: cost weight, translation, transformation, orientation [J]
PAPER = {
    "zigzag": (382.26, 32.39, 19.52, 11.35),
    "spiral": (384.32, 30.32, 19.11, 10.83),
    "aco": (322.15, 25.51, 17.95, 10.13),
    "rl-ppo": (315.36, 26.24, 15.56, 9.35),
}
CATEGORIES = ("translation", "transformation", "orientation")
FREE = ("turn_friction_coefficient", "servo_friction_coefficient")
ROBOT_KEYS = {"turn_friction_coefficient": "turn_mu",
              "servo_friction_coefficient": "servo_friction_mu"}


def tours(map_name: str, seed: int):
    robot = ht.load_robot()
    ws = ht.workspace(map_name)
    tiling = ht.tile(ws, "auto", seed=seed)
    out = {}
    for solver in PAPER:
        plan = ht.planning.pipeline.plan(ws, robot, ht.PlanParams(solver=solver, seed=seed),
                                         tiling=tiling)
        motion = plan_motion(plan)
        out[solver] = (float(plan.cost.total), motion)
    return robot, out


def predict(model: tj.PowerModel, motions) -> np.ndarray:
    """(methods, 3) motion energy per category [J] (idle off)."""
    bare = replace(model, idle_power_W=0.0)
    rows = []
    for _, motion in motions.values():
        acc = np.zeros(3)
        for t in motion.tours:
            r = tj.energy(t.trajectory, list(t.loads), bare)
            acc += (r.translation_J, r.transformation_J, r.orientation_J)
        rows.append(acc)
    return np.array(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="testbed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="write the result as Markdown here")
    args = ap.parse_args(argv)
    robot, motions = tours(args.map, args.seed)
    scale = np.array([motions[s][0] / PAPER[s][0] for s in PAPER])
    target = np.array([PAPER[s][1:] for s in PAPER]) * scale[:, None]
    start = robot_power_model(robot)

    def model_of(x):
        return replace(start, **dict(zip(FREE, (float(v) for v in x[:-1]), strict=True)))

    def residual(x):
        return (predict(model_of(x), motions) / (x[-1] * target) - 1.0).ravel()

    x0 = np.array([*(getattr(start, f) for f in FREE), 1.0])
    fit = least_squares(residual, x0, bounds=(1e-9, np.inf), x_scale="jac")
    model, s = model_of(fit.x), float(fit.x[-1])
    pred = predict(model, motions)
    target = target * s
    lines = [
        f"# Power-model calibration against the paper's Table 4 (map {args.map}, seed "
        f"{args.seed})",
        "",
        f"Command: `{recorded_command('bench_calibrate.py', argv or sys.argv[1:])}`",
        "",
        "Target = s x paper J x (our tour's cost weight / the paper's), with the fitted "
        f"scale s = {s:.3f} (our J per paper J); fitted = motion energy of the exported "
        "sequential trajectories (idle excluded).",
        "",
        "| tour | cost weight ours / paper | category | target (J) | fitted (J) | residual |",
        "|---|---|---|---|---|---|",
    ]
    for i, s in enumerate(PAPER):
        for c, cat in enumerate(CATEGORIES):
            lines.append(f"| {s} | {motions[s][0]:.2f} / {PAPER[s][0]:.2f} | {cat} | "
                         f"{target[i, c]:.2f} | {pred[i, c]:.2f} | "
                         f"{(pred[i, c] / target[i, c] - 1) * 100:+.1f} % |")
    share_t = target.sum(axis=0) / target.sum()
    share_p = pred.sum(axis=0) / pred.sum()
    rms = float(np.sqrt(np.mean((pred / target - 1) ** 2)))
    lines += [
        "",
        "Split over the four tours (translation / transformation / orientation): paper "
        + " / ".join(f"{v * 100:.0f} %" for v in share_t) + ", fitted "
        + " / ".join(f"{v * 100:.0f} %" for v in share_p) + f"; RMS relative residual "
        f"{rms * 100:.1f} %.",
        "",
        "Fitted (robot.toml [power]): " + ", ".join(
            f"{ROBOT_KEYS[f]} = {getattr(model, f):.4f}" for f in FREE),
        "",
        "Held fixed: " + ", ".join(f"{k} = {getattr(model, k)}" for k in (
            "rolling_coefficient", "drive_efficiency", "copper_coefficient_W_per_N2",
            "servo_efficiency",
            "servo_copper_W_per_Nm2", "servo_hold_W")) + f"; masses {list(robot.blocks_kg)} kg.",
    ]
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
