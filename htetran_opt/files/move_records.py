"""plan.json's per-move motion records and the tiles no safe motion reaches.

``moves[]`` (one per move of every region tour, in tour order): ``from``, ``to`` (tile
indices), ``method`` (``direct-source``: shape change and turn at the source, then one straight
drive; ``direct-target``: drive first, turn and change shape at the target; ``search``: the
configuration-lattice shortest path), ``cost`` {translation, transformation, orientation,
total} as driven [kg m], ``length_m`` (distance the pose point drives), ``straight_m``,
``clearance_m`` (smallest distance of the swept body from a blocked wedge, at most half a cell)
and ``motion``: the parts in order, each ``{kind: swing|spin|drive, shape, to: [x, y, psi, h1,
h2, h3]}`` (the pose after the part; one sequential trajectory phase each).

``unreachable_tiles[]``: tiles of the tiling that no collision-free motion joins to the rest
of their region, removed from the tour and counted as uncovered: ``region``, ``morphology``,
``rotation``, ``blocks`` [[cx, cy, d] x 4], ``waypoint`` [x, y, heading].
"""

from __future__ import annotations

from htetran_opt.model.lattice import MORPHOLOGIES


def move_records(plan) -> list[dict]:
    out = []
    for m in plan.moves:
        if m.terms is None:
            continue
        t = [float(v) for v in m.terms]
        out.append({
            "from": int(m.src), "to": int(m.dst), "method": m.method,
            "cost": {"translation": t[0], "transformation": t[1], "orientation": t[2],
                     "total": float(sum(t))},
            "length_m": float(m.length_m), "straight_m": float(m.straight_m),
            "clearance_m": None if m.clearance_m is None else float(m.clearance_m),
            "motion": [{"kind": p["kind"], "shape": MORPHOLOGIES[p["shape"]],
                        "to": [float(v) for v in p["to"]]} for p in m.motion],
        })
    return out


def unreachable_records(plan) -> list[dict]:
    return [{"region": u["region"], "morphology": MORPHOLOGIES[u["morphology"]],
             "rotation": u["rotation"], "blocks": u["blocks"], "waypoint": u["waypoint"]}
            for u in getattr(plan, "unreachable", ())]


def unreachable_line(doc: dict) -> str | None:
    """The CLI summary line about unreachable tiles (None when there are none)."""
    bad = doc.get("unreachable_tiles") or []
    if not bad:
        return None
    where = ", ".join(f"{u['morphology']} at ({u['waypoint'][0]:.2f}, {u['waypoint'][1]:.2f}) m"
                      for u in bad[:5])
    more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
    return (f"{len(bad)} tile(s) unreachable without a collision, left out of the tour and "
            f"counted uncovered: {where}{more}")
