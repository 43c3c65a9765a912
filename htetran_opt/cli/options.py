"""``KEY=VALUE`` command-line pairs (``tsp --option``, ``train --set``) as a dict."""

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
