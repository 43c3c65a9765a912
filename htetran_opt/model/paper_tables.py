"""Tables 1 and 2 of the paper (Le et al., Sensors 2021), transcribed exactly as printed, and
the list of printed entries the ``paper`` energy profile resolves from the hinge model.

Rows are the source shape, columns the destination. Each cell lists blocks B1..B4; a tuple is
two successive rotations of that block with the two turning lengths ("l1", "l2").
Angles are in units of pi. ``THETA_PI`` and ``LENGTH`` are the tables as printed (the
``paper-as-printed`` profile reads them literally: |theta| with the length printed for that
block, 0 where none is printed, so triangle <-> parallelogram costs nothing there).

``RESOLVED`` lists every entry that cannot be taken as printed, with why (``problems``):
the two tables disagree on which blocks turn (``# FLAG`` below); B2 turns, although the paper
(Sect. 2) says B2 is the anchor that "does not involve any reconfiguration process"; an angle
of 7pi/4 (315 deg) exceeds every servo limit the paper gives (SM1 180 deg, SM2 and SM3
270 deg); l2, the length of a *second* rotation, is given to a single rotation. The ``paper``
profile prices each such entry from the hinge model instead (``morphology.kinematic_swings``:
B2 held still, hinges h1, h2, h3 turned in turn the way the servo range allows, each swung
block paying |theta| times its distance from the turning hinge, which is how the paper
defines l1 and l2), and takes the other entries as printed. With that, no change between two
different shapes costs 0 in ``paper``.
"""

ORDER = ("rectangle", "triangle", "parallelogram", "curve", "square")

# Table 1 — required turning angle theta of each block during shapeshifting (x pi rad).
THETA_PI = {
    "rectangle": {
        "rectangle": (0, 0, 0, 0),
        "triangle": (0, 0, 0, 1),
        "parallelogram": (-1, 0, 0, 1),
        # FLAG: Table 1 turns B1 B2 B3, Table 2 gives lengths to B1 B2 B4, and the text
        # (Sect. 4) says B1 B2 B3 with lengths l1 l1 l1.
        "curve": (-0.5, -1.75, -1.75, 0),
        "square": (0, 0, -1.75, (1, -1.75)),
    },
    "triangle": {
        "rectangle": (0, 0, 0, -1),
        "triangle": (0, 0, 0, 0),
        # FLAG: Table 1 turns B4, Table 2 gives a length to B1.
        "parallelogram": (0, 0, 0, -1),
        "curve": (-1.75, -1.75, 0, 0),
        "square": (-1.75, -1.75, 0, -1.75),
    },
    "parallelogram": {
        "rectangle": (1, 0, 0, -1),
        # FLAG: Table 1 turns B4, Table 2 gives a length to B1.
        "triangle": (0, 0, 0, 1),
        "parallelogram": (0, 0, 0, 0),
        "curve": ((1, -1.75), -1.75, 0, -1.75),
        "square": ((1, -1.75), -1.75, 0, 0),
    },
    "curve": {
        "rectangle": (0.5, 1.75, 1.75, 0),
        "triangle": (1.75, 1.75, 0, 0),
        "parallelogram": ((-1, 1.75), 1.75, 0, 1.75),
        "curve": (0, 0, 0, 0),
        "square": (0, 0, 0, -1.75),
    },
    "square": {
        "rectangle": (0, 0, 1.75, (-1, 1.75)),
        "triangle": (1.75, 1.75, 0, 1.75),
        "parallelogram": ((-1, 1.75), 1.75, 0, 0),
        "curve": (0, 0, 0, 1.75),
        "square": (0, 0, 0, 0),
    },
}

# Table 2 — turning length of each block during shapeshifting (0 = none printed).
LENGTH = {
    "rectangle": {
        "rectangle": (0, 0, 0, 0),
        "triangle": (0, 0, 0, "l1"),
        "parallelogram": ("l1", 0, 0, "l1"),
        "curve": ("l2", "l1", 0, "l1"),  # FLAG: see Table 1 above
        "square": (0, 0, "l1", ("l1", "l2")),
    },
    "triangle": {
        "rectangle": (0, 0, 0, "l1"),
        "triangle": (0, 0, 0, 0),
        "parallelogram": ("l1", 0, 0, 0),  # FLAG: see Table 1 above
        "curve": ("l2", "l1", 0, 0),
        "square": ("l2", "l1", 0, "l1"),
    },
    "parallelogram": {
        "rectangle": ("l1", 0, 0, "l1"),
        "triangle": ("l1", 0, 0, 0),  # FLAG: see Table 1 above
        "parallelogram": (0, 0, 0, 0),
        "curve": (("l1", "l2"), "l1", 0, "l1"),
        "square": (("l1", "l2"), "l1", 0, 0),
    },
    "curve": {
        "rectangle": ("l1", "l1", "l1", 0),
        "triangle": ("l1", "l1", 0, 0),
        "parallelogram": (("l1", "l2"), "l1", 0, "l1"),
        "curve": (0, 0, 0, 0),
        "square": (0, 0, 0, "l1"),
    },
    "square": {
        "rectangle": (0, 0, "l1", ("l1", "l2")),
        "triangle": ("l1", "l1", 0, "l1"),
        "parallelogram": (("l1", "l2"), "l1", 0, 0),
        "curve": (0, 0, 0, "l1"),
        "square": (0, 0, 0, 0),
    },
}

#: (source, destination) pairs whose Table 1 and Table 2 disagree on which blocks turn.
INCONSISTENT = (
    ("rectangle", "curve"),
    ("triangle", "parallelogram"),
    ("parallelogram", "triangle"),
)

#: The servo limits the paper gives (SM1 180 deg, SM2 and SM3 270 deg), in units of pi.
SERVO_LIMIT_PI = 1.5


def _blocks(cell) -> set[int]:
    return {b for b, v in enumerate(cell) if (v != 0 if not isinstance(v, tuple) else any(v))}


def problems(src: str, dst: str) -> tuple[str, ...]:
    """Why the printed entry src -> dst cannot be used as printed (empty: it can)."""
    if src == dst:
        return ()
    theta, length = THETA_PI[src][dst], LENGTH[src][dst]
    out = []
    if _blocks(theta) != _blocks(length):
        out.append("Tables 1 and 2 disagree on which blocks turn")
    if _blocks(theta) & {1}:
        out.append("B2 turns (the paper: B2 never reconfigures)")
    angles = [abs(a) for v in theta for a in (v if isinstance(v, tuple) else (v,))]
    if max(angles) > SERVO_LIMIT_PI:
        out.append("|theta| = 7pi/4 exceeds every servo limit (180, 270 deg)")
    if any(not isinstance(t, tuple) and t != 0 and lv == "l2"
           for t, lv in zip(theta, length, strict=True)):
        out.append("l2 (a second rotation's length) given to a single rotation")
    return tuple(out)


#: (source, destination) -> the problems of every printed entry the ``paper`` profile
#: resolves from the hinge model (16 of the 20 shape changes; the other four are printed
#: consistently and used as printed).
RESOLVED = {(s, d): problems(s, d) for s in ORDER for d in ORDER if problems(s, d)}

# Tables 3 and 4 of the paper, as printed (the replication report sets ours beside them).
# Table 3 (simulation): 2-D distance [m], total cost weight [printed "Nm"], running time [s];
# the text gives no RL row ("around 7 % better than ACO").
TABLE3 = {
    "zigzag": {"distance_m": 51.43, "cost": 382.26, "running_time_s": 0.05},
    "spiral": {"distance_m": 50.91, "cost": 384.32, "running_time_s": 0.06},
    "ACO": {"distance_m": 49.42, "cost": 322.15, "running_time_s": 6.21},
}
# Table 4 (real testbed): cost weight, energy [J] and its translation / transformation /
# orientation split [J], travel time [s].
TABLE4 = {
    "zigzag": {"cost": 382.26, "energy_J": 63.26, "translation_J": 32.39,
               "transformation_J": 19.52, "orientation_J": 11.35, "time_s": 1683},
    "spiral": {"cost": 384.32, "energy_J": 60.26, "translation_J": 30.32,
               "transformation_J": 19.11, "orientation_J": 10.83, "time_s": 1679},
    "ACO": {"cost": 322.15, "energy_J": 53.59, "translation_J": 25.51,
            "transformation_J": 17.95, "orientation_J": 10.13, "time_s": 1244},
    "RL": {"cost": 315.36, "energy_J": 51.15, "translation_J": 26.24,
           "transformation_J": 15.56, "orientation_J": 9.35, "time_s": 1212},
}
#: The zigzag / spiral linking threshold of the paper (Sect. 4: "less than the defined
#: threshold of 5"; no unit printed). Read as 5 grid cells: the paper's waypoints live on its
#: tiling grid, whose cell is ours (the block's hypotenuse, robot.cell_size_m).
SWEEP_THRESHOLD_CELLS = 5
