"""The parts of a planned move and how they group into trajectory segments.

A move between two tiles is a sequence of *parts* (:mod:`htetran_opt.motion.sweep`): a swing
(one hinge turns, B2 still), a spin (a quarter turn about the pose point) or a drive (a
straight translation). Poses are in cell units (x, y in cells), angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Part:
    kind: str  # "swing" | "spin" | "drive"
    q_from: np.ndarray  # (6,) cell units (x, y in cells), angles in rad
    q_to: np.ndarray
    morph_from: int
    morph_to: int


@dataclass(frozen=True, eq=False)
class MovePlan:
    """A planned move: its parts, trajectory segment end poses, and its priced terms."""

    parts: tuple[Part, ...]
    method: str  # "direct-source" | "direct-target" | "search"
    terms: tuple[float, float, float]  # translation, transformation, orientation [kg m]
    driven_cells: float = 0.0
    segments: tuple = field(default=(), repr=False)  # end poses (cell units) of each segment

    @property
    def cost(self) -> float:
        return float(sum(self.terms))


def segment_ends(parts) -> tuple:
    """End poses of the trajectory segments: each holds at most one swing, then one spin,
    then one drive (the order of a sequential segment's phases)."""
    rank = {"swing": 0, "spin": 1, "drive": 2}
    out, last = [], -1
    for p in parts:
        r = rank[p.kind]
        if out and r > last:
            out[-1] = p.q_to
        else:
            out.append(p.q_to)
        last = r
    return tuple(out)


def price_parts(parts, mass: float, cell_m: float, model, method: str) -> MovePlan:
    """The move of ``parts`` priced as driven [kg m]: translation = total mass x distance
    driven (the body translates rigidly), transformation = the model's cost of each swing,
    orientation = the shape's orientation lever x the angle turned."""
    tr = tf = ori = 0.0
    driven = 0.0
    for p in parts:
        if p.kind == "drive":
            d = float(np.hypot(*(p.q_to[:2] - p.q_from[:2])))
            driven += d
            tr += mass * d * cell_m
        elif p.kind == "swing":
            tf += float(model.transformation[p.morph_from, p.morph_to])
        else:
            ori += float(model.orientation[p.morph_from]) * abs(p.q_to[2] - p.q_from[2])
    return MovePlan(tuple(parts), method, (tr, tf, ori), driven, segment_ends(parts))
