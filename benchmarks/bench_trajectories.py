"""Speed and sequential-vs-blended benchmark of the trajectories package.

    python benchmarks/bench_trajectories.py [--segments 1000] [--ocp-segments 20] [--seed 0]
                                            [--out benchmarks/results/trajectories.md]

The synthetic plan walks a 0.297 m grid like a tiling tour: each step goes to a neighbouring
cell (a quarter of the steps diagonal, some two cells), the heading takes one of the four
lattice directions, and the hinges take the angles of one of the five morphologies
(DESIGN.md section 3 table). Only the trajectories package is used.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from trajectories import Limits, Loads, PowerModel, build_trajectory, energy, export
from trajectories.ocp import solve_segment, tradeoff_curve
from trajectories.profile import RuckigPlanner, continuous_goal, phase_specs

CELL = 0.297
SHAPES_DEG = {
    "square": (270, 270, 270),
    "triangle": (270, 180, 270),
    "rectangle": (270, 180, 90),
    "curve": (270, 270, 180),
    "parallelogram": (90, 180, 270),
}


def synthetic_plan(n_segments: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    shapes = np.radians(np.array(list(SHAPES_DEG.values()), dtype=float))
    steps = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, 1], [2, 0], [0, 2]])
    p = np.array([0.0, 0.0])
    out = np.empty((n_segments + 1, 6))
    for i in range(n_segments + 1):
        out[i, :2] = p
        out[i, 2] = (math.pi / 2) * rng.integers(0, 4) - math.pi  # in [-pi, pi)
        out[i, 3:] = shapes[rng.integers(0, len(shapes))]
        p = p + CELL * steps[rng.choice(len(steps), p=[0.2, 0.1, 0.2, 0.1, 0.15, 0.1, 0.1, 0.05])]
    return out


def timed(fn, repeat: int = 3):
    """Best wall time of ``repeat`` calls and the last value; the best CPU time of the calls
    goes to ``CPU[fn]`` (shared cores: the CPU time is the steadier figure)."""
    best, best_cpu, val = math.inf, math.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        val = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    CPU[fn] = best_cpu
    return best, val


CPU: dict = {}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=1000)
    ap.add_argument("--ocp-segments", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    lim, loads, model = Limits.default(), Loads.example(), PowerModel()
    wp = synthetic_plan(args.segments, args.seed)
    n = args.segments
    rows: list[str] = []

    def say(line: str = "") -> None:
        print(line)
        rows.append(line)

    say(
        f"synthetic plan: {n} segments, seed {args.seed}, Limits.default(), Loads.example(), "
        "PowerModel() defaults"
    )
    say()
    # raw ruckig: one calculate per phase, no Python bookkeeping beyond the planner
    planner = RuckigPlanner()
    specs = []
    q = wp[0]
    for k in range(n):
        g = continuous_goal(q, wp[k + 1])
        specs.extend(phase_specs(q, g, lim, "sequential"))
        q = g
    t_raw, _ = timed(lambda: [planner.plan(s) for s in specs])
    say("| step | sequential | blended |")
    say("|---|---|---|")
    res, per_segment = {}, {}
    for mode in ("sequential", "blended"):
        ref = lambda mode=mode: build_trajectory(wp, lim, mode=mode, batch=False)  # noqa: E731
        per_segment[mode] = (timed(ref)[0], CPU[ref])
        fn = lambda mode=mode: build_trajectory(wp, lim, mode=mode)  # noqa: E731
        tp, traj = timed(fn)
        per_segment[mode] += (CPU[fn],)
        ts, smp = timed(lambda traj=traj: traj.sample(100.0))
        te, rep = timed(lambda traj=traj: energy(traj, loads, model))
        res[mode] = (tp, ts, te, traj, smp, rep)
    s, b = res["sequential"], res["blended"]
    say(
        f"| plan {n} segments (build_trajectory) | {s[0] * 1e3:.1f} ms "
        f"({n / s[0]:,.0f} seg/s) | {b[0] * 1e3:.1f} ms ({n / b[0]:,.0f} seg/s) |"
    )
    ps, pb = per_segment["sequential"], per_segment["blended"]
    say(
        f"| plan, CPU time | {ps[2] * 1e3:.1f} ms ({n / ps[2]:,.0f} seg/s) | {pb[2] * 1e3:.1f} ms "
        f"({n / pb[2]:,.0f} seg/s) |"
    )
    say(
        f"| plan phase by phase (`batch=False`, the reference) | {ps[0] * 1e3:.1f} ms "
        f"({n / ps[0]:,.0f} seg/s; CPU {n / ps[1]:,.0f}) | {pb[0] * 1e3:.1f} ms "
        f"({n / pb[0]:,.0f} seg/s; CPU {n / pb[1]:,.0f}) |"
    )
    say(
        f"| sample at 100 Hz | {s[1] * 1e3:.1f} ms ({len(s[4]):,} samples; {n / s[1]:,.0f} seg/s)"
        f" | {b[1] * 1e3:.1f} ms ({len(b[4]):,} samples; {n / b[1]:,.0f} seg/s) |"
    )
    say(f"| energy (per-phase grid, 100 Hz) | {s[2] * 1e3:.1f} ms | {b[2] * 1e3:.1f} ms |")
    say(f"| plan + sample + energy | {sum(s[:3]):.3f} s | {sum(b[:3]):.3f} s |")
    say(f"| trajectory time [s] | {s[5].time_s:.1f} | {b[5].time_s:.1f} |")
    say(f"| energy [J] | {s[5].energy_J:.1f} | {b[5].energy_J:.1f} |")
    for f in (
        "translation_J",
        "transformation_J",
        "orientation_J",
        "idle_J",
        "rolling_J",
        "inertial_J",
        "copper_J",
    ):
        say(f"| {f} | {getattr(s[5], f):.1f} | {getattr(b[5], f):.1f} |")
    say()
    say(
        f"raw ruckig (sequential, {len(specs)} phases, one `calculate` each + piece extraction): "
        f"{t_raw * 1e3:.1f} ms, {len(specs) / t_raw:,.0f} phases/s"
    )
    # vectorised evaluation vs ruckig at_time on one phase
    from ruckig import InputParameter, Ruckig
    from ruckig import Trajectory as RT

    otg, inp, rt = Ruckig(3), InputParameter(3), RT(3)
    inp.current_position, inp.target_position = [0.0] * 3, [1.3, -0.4, 0.7]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0] * 3, [2.0] * 3, [10.0] * 3
    otg.calculate(inp, rt)
    tt = np.linspace(0, rt.duration, 20000)
    t_at, _ = timed(lambda: [rt.at_time(x) for x in tt])
    one = build_trajectory(
        [[0] * 6, [0, 0, 0, 1.3, -0.4, 0.7]], Limits(lim.planar, lim.heading, lim.hinge[0])
    )
    t_vec, _ = timed(lambda: one.evaluate(tt))
    say(
        f"evaluation of 20,000 instants of a 3-DoF phase: ruckig at_time loop {t_at * 1e3:.1f} ms"
        f", vectorised pieces (all 6 DoFs) {t_vec * 1e3:.1f} ms"
    )
    # export of the whole sequential plan
    with tempfile.TemporaryDirectory() as d:
        for fmt, name in (("csv", "p.csv"), ("json", "p.json"), ("rosbag", "bag")):
            t0 = time.perf_counter()
            export(s[4], Path(d) / name, fmt)
            say(f"export {fmt} of {len(s[4]):,} samples: {time.perf_counter() - t0:.2f} s")
    say()
    # casadi per segment
    m = min(args.ocp_segments, n)
    say(f"casadi (Opti + IPOPT, N = 50 per phase), first {m} segments of the plan:")
    say()
    say("| mode | objective | median solve [ms] | max [ms] | T_ocp / T_ruckig (max) |")
    say("|---|---|---|---|---|")
    for mode in ("sequential", "blended"):
        times, ratios, etimes = [], [], []
        for k in range(m):
            r = solve_segment(wp[k], wp[k + 1], lim, mode=mode, objective="time")
            if r.ruckig_duration == 0.0:
                continue
            times.append(r.solve_time_s)
            ratios.append(r.duration / r.ruckig_duration)
            e = solve_segment(
                wp[k],
                wp[k + 1],
                lim,
                mode=mode,
                objective="energy",
                duration=1.5 * r.ruckig_duration,
                loads=loads,
                power_model=model,
            )
            etimes.append(e.solve_time_s)
        say(
            f"| {mode} | min time | {statistics.median(times) * 1e3:.0f} | "
            f"{max(times) * 1e3:.0f} | {max(ratios):.4f} |"
        )
        say(
            f"| {mode} | min energy, T = 1.5 T_min | {statistics.median(etimes) * 1e3:.0f} | "
            f"{max(etimes) * 1e3:.0f} | |"
        )
    say()
    for P in (model.idle_power_W, 0.05):
        c = tradeoff_curve(
            wp[0], wp[1], loads, lim, mode="blended", power_model=PowerModel(idle_power_W=P)
        )
        pts = ", ".join(
            f"{t:.2f} s: {e:.2f} J" for t, e in zip(c.durations_s, c.energies_J, strict=True)
        )
        say(f"time-energy curve of segment 0 (blended, P_idle = {P} W): {pts}")
    say()
    t0 = time.perf_counter()
    few = build_trajectory(
        wp[: m + 1],
        lim,
        mode="blended",
        speed=0.7,
        method="ocp",
        loads=loads,
        power_model=PowerModel(idle_power_W=0.05),
    )
    t_ocp = time.perf_counter() - t0
    fast = build_trajectory(wp[: m + 1], lim, mode="blended")
    slow = build_trajectory(wp[: m + 1], lim, mode="blended", speed=0.7)
    lowp = PowerModel(idle_power_W=0.05)
    say(
        f"speed 0.7 on the first {m} segments (blended, P_idle = 0.05 W): "
        f"ruckig stretch {slow.duration:.1f} s / {energy(slow, loads, lowp).energy_J:.2f} J; "
        f"ocp budget {few.duration:.1f} s / {energy(few, loads, lowp).energy_J:.2f} J "
        f"({t_ocp:.1f} s to plan); speed 1 {fast.duration:.1f} s / "
        f"{energy(fast, loads, lowp).energy_J:.2f} J"
    )
    if args.out:
        cmd = "python benchmarks/bench_trajectories.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(
            "# Trajectories benchmark\n\nCommand: `"
            + cmd.strip()
            + "`\n\n"
            + "\n".join(rows)
            + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
