"""PlanParams: one checked value for every choice of a plan; TOML in, the same defaults out;
mistakes named by field (or flag) and reported before any long work."""

import dataclasses
import tomllib

import pytest

from htetran_opt.bench.suites import Config
from htetran_opt.cli import main
from htetran_opt.errors import HtetranError
from htetran_opt.planning import params as P
from htetran_opt.planning import pipeline
from htetran_opt.planning.params import ParamsError, PlanParams


def test_empty_toml_equals_the_defaults(tmp_path):
    assert PlanParams.from_mapping(tomllib.loads("")) == PlanParams()
    f = tmp_path / "p.toml"
    f.write_text("")
    assert PlanParams.from_file(f) == PlanParams()
    assert Config.from_mapping({"solver": "zigzag"}) == Config("zigzag")


def test_toml_round_trip_and_normalised_values(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('solver = "aco"\ntime_limit = 2\nseed = 7\nclosed = false\n'
                 'tiling = "cpsat"\nmotion = "blended"\nspeed = 0.5\n'
                 '[options]\niterations = 5\n')
    p = PlanParams.from_file(f)
    assert (p.solver, p.time_limit, p.seed, p.closed, p.tiling, p.motion, p.speed) == (
        "aco", 2.0, 7, False, "cpsat", "blended", 0.5)
    assert isinstance(p.time_limit, float) and p.solver_options == {"iterations": 5}
    assert PlanParams.from_mapping(p.to_dict()) == p
    assert PlanParams.from_mapping({"time_limit": "none"}).time_limit is None
    hash(p)  # frozen and hashable: usable as a cache key


@pytest.mark.parametrize("doc, field, words", [
    ({"solvr": "aco"}, "solvr", "did you mean 'solver'"),
    ({"profile": "papr"}, "profile", "did you mean 'paper'"),
    ({"tiling": "cpsta"}, "tiling", "did you mean 'cpsat'"),
    ({"travel": "bee-line"}, "travel", "geodesic, straight"),
    ({"motion": "blend"}, "motion", "did you mean 'blended'"),
    ({"objective": "energi"}, "objective", "cost-weight"),
    ({"solver": "nearst"}, "solver", "unknown solver 'nearst'"),
    ({"time_limit": -1}, "time_limit", "positive number of seconds"),
    ({"time_limit": float("nan")}, "time_limit", "positive number of seconds"),
    ({"tiling_time_limit": None}, "tiling_time_limit", "positive number of seconds"),
    ({"seed": 1.5}, "seed", "non-negative integer"),
    ({"seed": -3}, "seed", "non-negative integer"),
    ({"seed": True}, "seed", "non-negative integer"),
    ({"closed": "yes"}, "closed", "true or false"),
    ({"pose_choice": 1}, "pose_choice", "true or false"),
    ({"speed": 0}, "speed", "expected a number in"),
    ({"speed": 1.5}, "speed", "expected a number in"),
    ({"options": [1, 2]}, "options", "table of solver options"),
])
def test_bad_values_name_the_file_and_field(doc, field, words):
    with pytest.raises(ParamsError) as err:
        PlanParams.from_mapping(doc, "suite.toml")
    assert err.value.field == field
    msg = str(err.value)
    assert msg.startswith(f"suite.toml: {field}: ") and words in msg and "\n" not in msg
    assert isinstance(err.value, HtetranError)


def test_direct_construction_checks_too():
    with pytest.raises(ParamsError, match="plan parameter profile"):
        PlanParams(profile="nope")
    with pytest.raises(ParamsError):
        dataclasses.replace(PlanParams(), speed=2.0)


def test_allowed_values_are_declared_once():
    """The CLI, the bench and the pipeline use the tuples of params (or their owners')."""
    from htetran_opt.cli import export as cli_export
    from htetran_opt.cli.main import build_parser
    from htetran_opt.model.morphology import PROFILES
    from htetran_opt.tiling import METHODS

    assert P.PROFILES is PROFILES and P.TILING_METHODS is METHODS
    assert cli_export.FORMATS is P.EXPORT_FORMATS
    assert pipeline.TRAVEL_MODES is P.TRAVEL_MODES
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices") and a.choices
               and "plan" in a.choices)
    choices = {a.dest: a.choices for a in sub.choices["plan"]._actions if a.choices}
    assert tuple(choices["profile"]) == P.PROFILES
    assert tuple(choices["tiling"]) == P.TILING_METHODS
    assert tuple(choices["travel"]) == P.TRAVEL_MODES
    assert tuple(choices["mode"]) == P.MOTION_MODES


def test_plan_checks_solver_options_before_tiling(monkeypatch, robot):
    """A bad solver option is refused before the (long) tiling starts."""
    import solvers
    from htetran_opt.maps.builtin import load_map

    def no_tiling(*a, **k):
        raise AssertionError("tiling ran before the options were checked")

    monkeypatch.setattr(pipeline, "tile", no_tiling)
    ws = load_map("scenario2", robot.cell_size_m)
    with pytest.raises(solvers.OptionError, match="no_such_option"):
        pipeline.plan(ws, robot, PlanParams(solver="aco", options={"no_such_option": 1}))
    with pytest.raises(TypeError, match="PlanParams"):
        pipeline.plan(ws, robot, {"solver": "aco"})


@pytest.mark.parametrize("args, flag", [
    (["--solver", "nearst"], "--solver"),
    (["--time-limit", "-1"], "--time-limit"),
    (["--time-limit", "nan"], "--time-limit"),
    (["--speed", "0"], "--speed"),
    (["--seed", "-1"], "--seed"),
])
def test_cli_mistakes_are_reported_before_any_work(tmp_path, capsys, monkeypatch, args, flag):
    """Issue 13 defect 14: a misspelt solver or a bad limit is named by its flag at once,
    never after tiling and never labelled 'tiling ... failed'."""
    def no_tiling(*a, **k):
        raise AssertionError("tiling ran")

    monkeypatch.setattr(pipeline, "tile", no_tiling)
    out = tmp_path / "o"
    assert main(["plan", "scenario2", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"htetran-opt: error: {flag}: "), err
    assert not any("tiling" in line for line in err)
    assert not out.exists()
