"""Fine-tuning: a new training run that starts from saved policy weights (``init``)."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from solvers import OptionError  # noqa: E402
from solvers.rl import checkpoint  # noqa: E402
from solvers.rl.config import PPOConfig  # noqa: E402
from solvers.rl.train import train  # noqa: E402
from tests.test_rl import TINY, sampler  # noqa: E402


def _weights(path):
    return {k: v.clone() for k, v in checkpoint.load_models(path)[1].state_dict().items()}


def test_init_starts_from_the_saved_policy_and_keeps_its_network(tmp_path):
    first = tmp_path / "first.pt"
    train(sampler, steps=2, cfg=TINY, curriculum=(6,), out=first)
    shipped = tmp_path / "shipped.pt"
    checkpoint.export(first, shipped)  # policy only, as the shipped weights
    start = _weights(shipped)

    # Stopped before its first batch, the new run's policy is exactly the file's, its
    # network settings the file's and its training settings the caller's.
    frozen = tmp_path / "frozen.pt"
    cfg = PPOConfig.from_dict(TINY.to_dict() | {"lr": 3e-4, "embed": 32, "seed": 5})
    rep = train(sampler, steps=1, cfg=cfg, curriculum=(6,), out=frozen, init=shipped,
                time_limit_s=1e-9)
    assert rep.step == 0
    saved = checkpoint.read(frozen)["config"]
    assert saved.embed == TINY.embed and saved.seed == 5 and saved.lr == 3e-4
    after = _weights(frozen)
    assert after.keys() == start.keys()
    assert all(torch.equal(after[k], start[k]) for k in start)

    # With a step size it trains away from the start, and the run resumes like any other.
    tuned = tmp_path / "tuned.pt"
    train(sampler, steps=2, cfg=TINY, curriculum=(6,), out=tuned, init=shipped)
    moved = _weights(tuned)
    assert any(not torch.equal(moved[k], start[k]) for k in start)
    assert train(sampler, steps=3, curriculum=(6,), out=tuned, resume=tuned).step == 3


def test_init_and_resume_together_are_refused(tmp_path):
    out = tmp_path / "run.pt"
    train(sampler, steps=1, cfg=TINY, curriculum=(6,), out=out)
    with pytest.raises(OptionError, match="not both"):
        train(sampler, steps=2, curriculum=(6,), out=out, resume=out, init=out)
    assert np.isfinite(checkpoint.read(out)["wall_s"])


def test_cli_init_refuses_a_network_setting_that_differs_from_the_file(tmp_path, capsys):
    from htetran_opt.cli import main

    first = tmp_path / "first.pt"
    train(sampler, steps=1, cfg=TINY, curriculum=(6,), out=first)
    base = ["train", "--tiles", "6", "--steps", "1", "--val-size", "0", "--pool", "2",
            "--quiet", "--init", str(first), "--out", str(tmp_path / "tuned.pt")]
    rc = main(base + ["--set", f"embed={2 * TINY.embed}"])
    err = capsys.readouterr().err
    assert rc == 2 and "embed" in err and str(TINY.embed) in err
    assert not (tmp_path / "tuned.pt").exists()
    # the file's own value, and a training setting, are accepted
    rc = main(base + ["--set", f"embed={TINY.embed}", "--set", "lr=0.0001",
                      "--set", "instances=2", "--set", "group=2"])
    assert rc == 0 and (tmp_path / "tuned.pt").is_file()
