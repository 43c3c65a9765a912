"""Packaging: one version source, the licence, type markers, LKH opt-in and its licence note."""

import importlib.metadata
import tomllib
from pathlib import Path

import htetran_opt
import solvers
import trajectories
from htetran_opt.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_one_version_source():
    project = _pyproject()["project"]
    assert "version" not in project and "version" in project["dynamic"]
    dyn = _pyproject()["tool"]["setuptools"]["dynamic"]["version"]
    assert dyn == {"attr": "htetran_opt.__version__"}
    assert importlib.metadata.version("htetran-opt") == htetran_opt.__version__


def test_licence_is_spdx_and_shipped():
    project = _pyproject()["project"]
    assert project["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "WITHOUT WARRANTY" in text
    assert importlib.metadata.metadata("htetran-opt")["License-Expression"] == "MIT"


def test_every_package_is_typed():
    for pkg in (htetran_opt, solvers, trajectories):
        assert (Path(pkg.__file__).parent / "py.typed").is_file(), pkg.__name__
    data = _pyproject()["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["*"]


def test_elkai_only_in_the_lkh_extra():
    extras = _pyproject()["project"]["optional-dependencies"]
    owners = [name for name, reqs in extras.items() if any(r.startswith("elkai") for r in reqs)]
    assert owners == ["lkh"]
    assert not any(r.startswith("elkai") for r in _pyproject()["project"]["dependencies"])


def test_solvers_command_prints_lkh_licence(capsys):
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    licence = solvers.SPECS["lkh"].licence
    assert licence and "non-commercial" in licence
    assert f"licence of lkh: {licence}" in out
