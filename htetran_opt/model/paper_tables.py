"""Tables 1 and 2 of the paper (Le et al., Sensors 2021), transcribed exactly as printed.

Rows are the source shape, columns the destination. Each cell lists blocks B1..B4; a tuple is
two successive rotations of that block with the two turning lengths ("l1", "l2").
Angles are in units of pi. Entries where the printed tables disagree are flagged with
``# FLAG``; they are kept as printed and the energy model uses |theta| with the length
printed for that block (0 where none is printed), as DESIGN §4 prescribes.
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
