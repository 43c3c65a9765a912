"""plan.json's per-move motion records (:class:`MoveRecord`) and the tiles no safe motion
reaches.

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

from dataclasses import dataclass

from htetran_opt.model.energy import CostBreakdown
from htetran_opt.model.lattice import MORPHOLOGIES


@dataclass(frozen=True)
class MovePart:
    """One part of a move: ``kind`` swing, spin or drive, in ``shape`` (a morphology name),
    ending at the pose ``to`` (x, y [m], psi, h1, h2, h3 [rad])."""

    kind: str
    shape: str
    to: tuple[float, ...]

    def to_dict(self) -> dict:
        return {"kind": self.kind, "shape": self.shape, "to": list(self.to)}


@dataclass(frozen=True)
class MoveRecord:
    """One move of a region tour as driven (plan.json ``moves[]``; fields in the module
    docstring): tiles ``src`` -> ``dst``, how it was found, its cost weight by term [kg m],
    distances [m] and clearance (None where not measured), and its parts in order."""

    src: int
    dst: int
    method: str
    cost: CostBreakdown
    length_m: float
    straight_m: float
    clearance_m: float | None
    motion: tuple[MovePart, ...]

    @classmethod
    def of(cls, move) -> MoveRecord:
        """The record of a planned move (a move of ``Plan.moves`` with its ``terms``)."""
        return cls(int(move.src), int(move.dst), move.method,
                   CostBreakdown.of_terms(*(float(v) for v in move.terms)),
                   float(move.length_m), float(move.straight_m),
                   None if move.clearance_m is None else float(move.clearance_m),
                   tuple(MovePart(p["kind"], MORPHOLOGIES[p["shape"]],
                                  tuple(float(v) for v in p["to"])) for p in move.motion))

    def to_dict(self) -> dict:
        return {"from": self.src, "to": self.dst, "method": self.method,
                "cost": self.cost.to_dict(), "length_m": self.length_m,
                "straight_m": self.straight_m, "clearance_m": self.clearance_m,
                "motion": [p.to_dict() for p in self.motion]}


def move_records(plan) -> list[MoveRecord]:
    """The records of the plan's moves that carry their cost terms, in tour order."""
    return [MoveRecord.of(m) for m in plan.moves if m.terms is not None]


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
