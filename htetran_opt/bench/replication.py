"""REPLICATION.md: the paper's Tables 3 and 4 beside this run's, for the ``paper`` suite.

The paper's testbed is its scenario-1 room, and Tables 3 and 4 print the same cost weights,
so both tables are set against our ``scenario1`` (``testbed`` is the same room); ``scenario2``
follows with our figures alone (the paper prints none for it). Rows are the paper's methods
(zigzag, spiral, ACO, RL) with the solver that plays each here, then the solvers the paper does
not have. Absolute sizes cannot transfer (the paper prints neither its map nor its tile size,
block masses or turning lengths), so each table is followed by the ratios to ACO, paper and
ours, and the report ends with every deviation we know of and its cause, with our numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from htetran_opt.bench.records import BenchRow, number
from htetran_opt.model.paper_tables import SWEEP_THRESHOLD_CELLS, TABLE3, TABLE4

#: The paper's methods and the solvers that play them here (RL: the network as the paper
#: wrote it, then the shipped policy with its cost prior).
METHODS = (("zigzag", "zigzag"), ("spiral", "spiral"), ("ACO", "aco"),
           ("RL", "rl-ppo-pure"), ("RL", "rl-ppo"))
TABLE_MAP = "scenario1"

_COLS = ("path_length_m", "cost", "compute_time_s", "energy_J", "energy_translation_J",
         "energy_transformation_J", "energy_orientation_J", "time_s", "n", "gap",
         "cost_transformation", "cost_orientation")


def means(rows: Sequence[BenchRow]) -> dict[tuple[str, str], dict[str, float]]:
    """(map, solver) -> mean of each column over the successful runs (and ``runs``)."""
    acc: dict[tuple[str, str], dict[str, list[float]]] = {}
    for r in rows:
        if not r.ok:
            continue
        rec = acc.setdefault((r.map, r.solver), {c: [] for c in _COLS})
        for c in _COLS:
            x = number(getattr(r, c))
            if x is not None:
                rec[c].append(x)
    out = {}
    for k, rec in acc.items():
        out[k] = {c: sum(v) / len(v) for c, v in rec.items() if v}
        out[k]["runs"] = max((len(v) for v in rec.values()), default=0)
    return out


def _f(x, digits=2) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def _ratio(a, b) -> str:
    return "—" if a is None or b in (None, 0) else f"{a / b:.3f}"


def _pct(a, b) -> str:
    return "—" if a is None or b in (None, 0) else f"{100 * (a / b - 1):+.1f} %"


def _solvers(m: dict, map_name: str) -> list[str]:
    return [s for (mp, s) in m if mp == map_name]


def _beside_paper(m, map_name, head: list[str], cells: Callable[[str, dict], list[str]], *,
                  mark_missing: bool = True) -> list[str]:
    """A paper-vs-here table: ``head`` (title, header rows), then a row per paper method with
    the solver that plays it here, then the solvers the paper does not have (paper cells from
    an empty record, so "—"); ``cells(paper method or "", our means)`` gives a row's cells
    after the two name columns."""
    lines = list(head)
    played = {solver for _, solver in METHODS}
    for paper, solver in METHODS:
        o = m.get((map_name, solver)) or {}
        name = solver + ("" if o or not mark_missing else " (not run)")
        lines.append(f"| {paper} | {name} | " + " | ".join(cells(paper, o)) + " |")
    for solver in _solvers(m, map_name):
        if solver not in played:
            lines.append(f"| — | {solver} | " + " | ".join(cells("", m[(map_name, solver)]))
                         + " |")
    lines.append("")
    return lines


def _table3(m, map_name) -> list[str]:
    head = [f"### Table 3 — simulation: paper vs `{map_name}`", "",
            "| approach (paper) | solver here | 2-D distance (m) paper | here | "
            "cost weight paper (Nm) | here (kg·m) | running time (s) paper | here |",
            "|---|---|---|---|---|---|---|---|"]

    def cells(paper: str, o: dict) -> list[str]:
        p = TABLE3.get(paper, {})
        return [_f(p.get("distance_m")), _f(o.get("path_length_m")), _f(p.get("cost")),
                _f(o.get("cost")), _f(p.get("running_time_s")), _f(o.get("compute_time_s"), 3)]

    return _beside_paper(m, map_name, head, cells)


def _table4(m, map_name) -> list[str]:
    keys = (("cost", "cost", 2), ("energy_J", "energy_J", 2),
            ("translation_J", "energy_translation_J", 2),
            ("transformation_J", "energy_transformation_J", 2),
            ("orientation_J", "energy_orientation_J", 2), ("time_s", "time_s", 0))
    head = [f"### Table 4 — testbed: paper vs `{map_name}` (the testbed room)", "",
            "Each cell: paper / here. Cost weight in the paper's Nm / our kg·m; energy and its "
            "split in J; travel time in s.", "",
            "| method (paper) | solver here | cost weight | energy | translation | "
            "transformation | orientation | travel time |",
            "|---|---|---|---|---|---|---|---|"]

    def cells(paper: str, o: dict) -> list[str]:
        p = TABLE4.get(paper, {})
        return [f"{_f(p.get(pk), d)} / {_f(o.get(ok), d)}" for pk, ok, d in keys]

    return _beside_paper(m, map_name, head, cells)


def _ratios(m, map_name) -> list[str]:
    aco = m.get((map_name, "aco"), {})
    cols = (("2-D distance", "distance_m", "path_length_m", TABLE3),
            ("cost weight", "cost", "cost", TABLE4), ("energy", "energy_J", "energy_J", TABLE4),
            ("travel time", "time_s", "time_s", TABLE4))
    head = [f"### Ratios to ACO (`{map_name}`) — the quantity that can transfer", "",
            "Each cell: paper / here (method ÷ ACO; below 1 is better than ACO).", "",
            "| method (paper) | solver here | " + " | ".join(c[0] for c in cols) + " |",
            "|---|---|" + "---|" * len(cols)]

    def cells(paper: str, o: dict) -> list[str]:
        return [f"{_ratio(table.get(paper, {}).get(pk), table.get('ACO', {}).get(pk))} / "
                f"{_ratio(o.get(ok), aco.get(ok))}" for _, pk, ok, table in cols]

    return _beside_paper(m, map_name, head, cells, mark_missing=False)


def _ours_only(m, map_name) -> list[str]:
    lines = [f"### `{map_name}` (the paper prints no figures for its scenario 2)", "",
             "| solver | 2-D distance (m) | cost weight (kg·m) | energy (J) | travel time (s) | "
             "running time (s) | cost ÷ ACO |", "|---|---|---|---|---|---|---|"]
    aco = m.get((map_name, "aco"), {})
    for solver in _solvers(m, map_name):
        o = m[(map_name, solver)]
        lines.append(f"| {solver} | {_f(o.get('path_length_m'))} | {_f(o.get('cost'))} | "
                     f"{_f(o.get('energy_J'))} | {_f(o.get('time_s'), 0)} | "
                     f"{_f(o.get('compute_time_s'), 3)} | "
                     f"{_ratio(o.get('cost'), aco.get('cost'))} |")
    lines.append("")
    return lines


def _share(rec) -> str:
    """Transformation + orientation share of a solver's cost weight."""
    if not rec or not rec.get("cost") or "cost_transformation" not in rec:
        return "—"
    share = (rec["cost_transformation"] + rec.get("cost_orientation", 0.0)) / rec["cost"]
    return f"{100 * share:.1f} %"


def _paper_share(method: str) -> str:
    rec = TABLE4[method]
    return f"{100 * (rec['transformation_J'] + rec['orientation_J']) / rec['energy_J']:.1f} %"


def _deviations(m, rows, tiles_of) -> list[str]:
    s1 = {s: m[(TABLE_MAP, s)] for (mp, s) in m if mp == TABLE_MAP}

    def get(solver, col):
        return s1.get(solver, {}).get(col)

    out = ["## Deviations and their causes", ""]
    dists = [v["path_length_m"] for v in s1.values() if "path_length_m" in v]
    costs = [v["cost"] for v in s1.values() if "cost" in v]
    times = [v["time_s"] for v in s1.values() if "time_s" in v]
    energies = [v["energy_J"] for v in s1.values() if "energy_J" in v]
    if dists and costs:
        out.append(
            f"1. **Absolute sizes.** Paper: 2-D distance 49.42–51.43 m, cost weight "
            f"315.36–384.32, travel time 1212–1683 s, energy 51.15–63.26 J. Here "
            f"(`{TABLE_MAP}`, {int(tiles_of.get(TABLE_MAP, 0))} tiles): "
            f"{min(dists):.2f}–{max(dists):.2f} m, {min(costs):.2f}–{max(costs):.2f} kg·m"
            + (f", {min(times):.0f}–{max(times):.0f} s, {min(energies):.1f}–"
               f"{max(energies):.1f} J" if times and energies else "")
            + ". Cause: the paper prints neither its rooms, its tile size in simulation, the "
            "block masses nor l1, l2 (ours: `robot.toml`), and labels the cost weight "
            "Σ m·d (kg·m) \"Nm\"; its energy, 51–63 J over 1212–1683 s, is an average of "
            "0.03–0.05 W, below any motor's idle draw, so it cannot be the battery energy our "
            "power model integrates. Only ratios between methods are compared.")
    z, sp, a = get("zigzag", "cost"), get("spiral", "cost"), get("aco", "cost")
    zd, ad = get("zigzag", "path_length_m"), get("aco", "path_length_m")
    if None not in (z, sp, a):
        order = "spiral costs more than zigzag" if sp > z else "zigzag costs more than spiral"
        out.append(
            f"2. **Sweeps.** Paper: zigzag {_pct(382.26, 322.15)} and spiral "
            f"{_pct(384.32, 322.15)} cost weight above ACO, spiral costing more than zigzag; "
            f"paths within {_pct(51.43, 49.42)} of ACO's. Here: zigzag {_pct(z, a)}, spiral "
            f"{_pct(sp, a)} ({order}); zigzag's path {_pct(zd, ad)} against ACO's. Both run "
            f"with the paper's linking rule (next waypoint nearer than {SWEEP_THRESHOLD_CELLS} "
            "grid cells when there is one; read as lattice cells, 5 × 0.297 m); "
            "`benchmarks/results/paper/no-threshold/pareto.md` has them without it. Cause: "
            "the sweeps order by position alone, ignoring shape and heading; shape changes "
            f"and turns are {_share(s1.get('zigzag'))} of zigzag's cost weight here and "
            f"{_share(s1.get('aco'))} of ACO's (the paper's Table 4 energy split: "
            f"{_paper_share('zigzag')} and {_paper_share('ACO')}).")
    rp, r = get("rl-ppo-pure", "cost"), get("rl-ppo", "cost")
    line = (f"3. **RL against ACO.** Paper: RL {_pct(315.36, 322.15)} cost weight, "
            f"{_pct(51.15, 53.59)} energy, {_pct(1212, 1244)} travel time against ACO (the "
            "text's \"around 7 %\" is not in its Table 4). Here: ")
    parts = []
    if rp is not None and a is not None:
        parts.append(f"rl-ppo-pure (the network as written, briefly trained) {_pct(rp, a)}")
    if r is not None and a is not None:
        parts.append(f"rl-ppo (shipped, with its cost prior) {_pct(r, a)}")
    ranked = sorted((v["cost"], k) for k, v in s1.items() if "cost" in v)
    if ranked and a is not None:
        parts.append(f"the cheapest tour as driven, {ranked[0][1]}, {_pct(ranked[0][0], a)}")
    out.append(line + ("; ".join(parts) or "not run") + ". Cause: the cost weight here is "
               "priced along the motions actually driven (whole-body moves around obstacles), "
               "not on the move-cost matrix the solvers minimise, so even `exact`, optimal on "
               "its matrix, need not drive the cheapest tour"
               + (f"; ACO drives {_pct(a, ranked[0][0])} above the cheapest tour, all any "
                  "method could gain over it here" if ranked and a is not None else "")
               + "; the RL policies' training is in `benchmarks/results/rl.md` (rl-ppo-pure: "
               "about 20 minutes on one shared core; rl-ppo: under 1.5 h).")
    ns = [v.get("n") for v in s1.values() if v.get("n") is not None]
    total = tiles_of.get(TABLE_MAP)
    if ns and total:
        toured = int(round(min(ns)))
        out.append(
            f"4. **Unreachable tiles.** The paper excludes waypoint 56 of scenario 1 and 46 of "
            f"scenario 2 (corners the robot cannot reach). Here the tiles with no collision-"
            f"free motion are excluded and reported by the planner: `{TABLE_MAP}` tours "
            f"{toured} of its {int(total)} tiles"
            + (f" ({int(total) - toured} excluded)" if toured < total else " (none excluded)")
            + "; `scenario2` tours "
            + (f"{int(round(m[('scenario2', 'aco')]['n']))} of {int(tiles_of.get('scenario2', 0))}"
               if ("scenario2", "aco") in m and "n" in m[("scenario2", "aco")] else "—")
            + ".")
    out.append(
        "5. **Energy model.** The `paper` profile prices the 16 of Table 1's 20 shape changes "
        "that the paper prints inconsistently (the tables disagree on the blocks, B2 turns, "
        "7π/4 beyond the servo limits, l2 on a single rotation) from the hinge model "
        "(README, \"Energy model\"); `paper-as-printed` uses the tables literally, where "
        "triangle ↔ parallelogram costs 0.")
    out.append(
        "6. **Running time.** Different machine (2 shared cores), different implementations "
        "and time limits (the suite's per-stage limit; ortools runs to it). The paper's ACO "
        "took 6.21 s; its sweeps 0.05–0.06 s.")
    out.append(
        "7. **Tilings.** As the paper, the suite tiles each map once by backtracking with the "
        "shapes in a seeded arbitrary order (tiling seed 0; the `pareto.csv` column "
        "`tiling_id` names the tiling); the paper's tilings are not printed, so ours differ. "
        "Every exact tiling of our rooms uses all five shapes.")
    out.append("")
    del rows
    return out


def replication_markdown(rows: Sequence[BenchRow], *, header: Sequence[str] = (),
                         tiles_of: dict[str, float] | None = None) -> str:
    """The report (see the module docstring); ``tiles_of``: map -> tiles of its tiling."""
    m = means(rows)
    tiles_of = tiles_of or {}
    lines = ["# Replication: the paper's Tables 3 and 4 beside ours", "", *header,
             "Paper figures from Le et al., *Sensors* 2021 (Tables 3, 4; "
             "`htetran_opt/model/paper_tables.py`). Ours: mean over the successful seeds of "
             "`pareto.csv` in this folder.", ""]
    lines += _table3(m, TABLE_MAP) + _table4(m, TABLE_MAP) + _ratios(m, TABLE_MAP)
    if any(mp == "scenario2" for mp, _ in m):
        lines += _ours_only(m, "scenario2")
    lines += _deviations(m, rows, tiles_of)
    return "\n".join(lines) + "\n"


def tiles_per_map(maps: Sequence[str]) -> dict[str, float]:
    """Free wedges / 4 of each built-in map (the tiles of an exact tiling)."""
    from htetran_opt.maps.builtin import DEFAULT_MAPS, load_map
    from htetran_opt.model.robot import load_robot

    cell_size_m = load_robot().cell_size_m
    return {name: float(load_map(name, cell_size_m).free.sum()) / 4 for name in maps
            if name in DEFAULT_MAPS}
