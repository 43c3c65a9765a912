"""benchmarks/best_known.py: extra LKH parameters are passed exactly, bad ones refused."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import best_known  # noqa: E402


def test_pairs_become_lkh_parameter_lines():
    text = best_known.lkh_params(["initial_period=300", " MAX_CANDIDATES = 6 "])
    assert text == "INITIAL_PERIOD = 300\nMAX_CANDIDATES = 6\n"
    assert best_known.lkh_params([]) == ""


@pytest.mark.parametrize("bad", ["INITIAL_PERIOD", "=3", "MAX_TRIALS=", "RUNS=3", "seed=2"])
def test_bad_or_owned_parameters_are_refused(bad):
    with pytest.raises(SystemExit, match="--lkh-param"):
        best_known.lkh_params([bad])


def test_lkh_param_needs_by_lkh():
    with pytest.raises(SystemExit):
        best_known.main(["--by", "ils", "--lkh-param", "MAX_TRIALS=5", "--instances", "x"])
