"""What the commands' parsers share: a subcommand's parser, the flags several commands take
(``--quiet``, ``--robot``, ``--seed``, ``--time-limit``), and ``KEY=VALUE`` pairs (``tsp
--option``, ``train --set``) as a dict."""

from __future__ import annotations

import json

import solvers


def parse_pairs(pairs: list[str], flag: str) -> dict:
    """Each ``KEY=VALUE`` of ``flag`` with VALUE read as JSON where it parses, else as text."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise solvers.OptionError(f"{flag}: expected KEY=VALUE, got {pair!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def add_command(sub, name: str, summary: str, description: str):
    """The parser of subcommand ``name``: ``summary`` in the command list, ``description`` at
    the top of its ``--help``."""
    return sub.add_parser(name, help=summary, description=description)


def add_quiet(p, text: str = "no progress lines on stderr") -> None:
    p.add_argument("--quiet", action="store_true", help=text)


def add_robot(p, note: str = "") -> None:
    """``--robot``: the robot description TOML (``note``: what the command takes from it)."""
    p.add_argument("--robot", default=None,
                   help=f"robot description TOML ({note + '; ' if note else ''}default: built-in)")


def add_seed(p, default: int = 0, text: str = "random seed") -> None:
    p.add_argument("--seed", type=int, default=default, help=f"{text} (default {default})")


def add_time_limit(p, default: float | None, text: str) -> None:
    """``--time-limit`` in seconds; ``text`` says what it limits and its default."""
    p.add_argument("--time-limit", type=float, default=default, help=text)
