"""The RL-PPO pointer-network solver: network, PPO, training, checkpoints, registry entry."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from solvers import OptionError, Problem, ProblemError, SolverError, solve  # noqa: E402
from solvers.registry import SPECS  # noqa: E402
from solvers.rl import checkpoint  # noqa: E402
from solvers.rl.config import PPOConfig  # noqa: E402
from solvers.rl.features import IN_DIM, encode, normalise_cost, rotate  # noqa: E402
from solvers.rl.policy import Critic, PointerPolicy  # noqa: E402
from solvers.rl.ppo import collect, ppo_loss, ppo_update, prepare, tour_costs  # noqa: E402
from solvers.rl.train import Validation, best_path, curriculum_size, train  # noqa: E402

TINY = PPOConfig(embed=16, hidden=16, instances=4, group=4, minibatch=8, epochs=2,
                 val_every=1, checkpoint_every_s=3600)


def instance(n, seed=0, asym=True):
    rng = np.random.default_rng(seed)
    xy = rng.integers(0, 8, (n, 2)) * 0.3 + rng.random((n, 2)) * 0.01
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    if asym:
        d = d * (1 + 0.3 * rng.random((n, n)))
    shapes = rng.integers(0, 5, n)
    d = d + 0.2 * (shapes[:, None] != shapes[None])
    feats = np.c_[xy, shapes, rng.integers(0, 4, n) * np.pi / 2]
    return feats, d


def sampler(rng, count, n):
    pairs = [instance(n, int(rng.integers(1 << 30))) for _ in range(count)]
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])


def models(cfg=TINY, seed=0):
    torch.manual_seed(seed)
    return PointerPolicy(cfg), Critic(cfg)


def batch(n=9, count=4, seed=0):
    feats, costs = sampler(np.random.default_rng(seed), count, n)
    return prepare(feats, costs, np.array([True, False] * (count // 2)), np.arange(count) % 4)


# ---- features ----------------------------------------------------------------------------

def test_rotation_keeps_distances_and_turns_headings():
    f, _ = instance(12)
    r = rotate(f, 1)
    d0 = np.hypot(*(f[:, None, :2] - f[None, :, :2]).transpose(2, 0, 1))
    d1 = np.hypot(*(r[:, None, :2] - r[None, :, :2]).transpose(2, 0, 1))
    assert np.allclose(d0, d1)
    assert np.allclose(np.mod(r[:, 3] - f[:, 3], 2 * np.pi), np.pi / 2)
    assert np.allclose(rotate(rotate(f, 3), 1)[:, :2], f[:, :2])
    # a quarter turn, not a mirror: the orientation of a triangle of tiles is kept
    a, b, c = f[:3, :2]
    ra, rb, rc = r[:3, :2]
    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    assert np.sign(cross(rb - ra, rc - ra)) == np.sign(cross(b - a, c - a))


def test_encode_inputs_and_canonical_order():
    f, _ = instance(10)
    x, order = encode(f, closed=True)
    assert x.shape == (10, IN_DIM) and x.dtype == np.float32
    assert sorted(order) == list(range(10))
    assert x[:, :2].min() >= 0 and x[:, :2].max() <= 1 + 1e-6
    assert np.allclose(x[:, 2:7].sum(1), 1) and np.all(x[:, 9] == 1)
    assert np.array_equal(x[:, 2:7].argmax(1), f[order, 2].astype(int))
    assert np.allclose(x[:, 7] ** 2 + x[:, 8] ** 2, 1)
    assert encode(f, closed=False)[0][:, 9].max() == 0
    two = encode(f[:, :2], closed=True)[0]  # x, y only (TSPLIB): shape and heading zero
    assert np.all(two[:, 2:9] == 0)


def test_bad_shape_column_is_a_clear_error():
    f, _ = instance(6)
    f[2, 2] = 7
    with pytest.raises(ProblemError, match="node 2"):
        encode(f, closed=True)


def test_normalised_cost_has_unit_mean_nearest_arc():
    _, d = instance(10)
    c = normalise_cost(d) + np.diag(np.full(10, np.inf))
    assert c.min(1).mean() == pytest.approx(1.0, rel=1e-5)


# ---- network -----------------------------------------------------------------------------

@pytest.mark.parametrize("greedy", [False, True])
def test_shapes_and_masks(greedy):
    policy, critic = models()
    prep = batch(n=9, count=4)
    b = 4
    start = torch.tensor([0, 3, 8, 5])
    gen = torch.Generator().manual_seed(1)
    tours, logp, ent = policy(prep.x, start, cost=prep.cost_in, greedy=greedy, generator=gen)
    assert tours.shape == (b, 9) and logp.shape == (b, 8) and ent.shape == (b, 8)
    for row in tours.tolist():
        assert sorted(row) == list(range(9))  # a tile is never chosen twice
    assert torch.equal(tours[:, 0], start)  # the start is honoured
    assert torch.all(logp <= 1e-6) and torch.all(torch.isfinite(logp))
    assert torch.allclose(logp[:, -1], torch.zeros(b), atol=1e-5)  # the last tile is forced
    assert critic(prep.x).shape == (b,)


def test_masks_hold_even_when_weights_push_for_visited_tiles():
    policy, _ = models()
    with torch.no_grad():
        policy.cost_weight_log.fill_(-30.0)  # no cost prior
        policy.pointer.v.mul_(1e4)
    prep = batch(n=8, count=2)
    for seed in range(5):
        gen = torch.Generator().manual_seed(seed)
        tours, _, _ = policy(prep.x.repeat(8, 1, 1), torch.zeros(16, dtype=torch.long),
                             cost=prep.cost_in[torch.arange(16) % 2], generator=gen)
        for row in tours.tolist():
            assert sorted(row) == list(range(8))


def test_teacher_forcing_reproduces_the_sampled_log_probabilities():
    policy, _ = models()
    prep = batch()
    gen = torch.Generator().manual_seed(3)
    start = torch.zeros(4, dtype=torch.long)
    tours, logp, _ = policy(prep.x, start, cost=prep.cost_in, generator=gen)
    again, logp2, _ = policy(prep.x, start, cost=prep.cost_in, actions=tours)
    assert torch.equal(again, tours)
    assert torch.allclose(logp, logp2, atol=1e-5)


def test_pure_pointer_without_cost_bias():
    cfg = TINY.replace(cost_bias=False)
    policy = PointerPolicy(cfg)
    prep = batch()
    tours, _, _ = policy(prep.x, torch.zeros(4, dtype=torch.long), greedy=True)
    assert all(sorted(r) == list(range(9)) for r in tours.tolist())
    with pytest.raises(ValueError, match="cost"):
        PointerPolicy(TINY)(prep.x, torch.zeros(4, dtype=torch.long))


def test_tour_costs_closed_and_open():
    c = torch.arange(16, dtype=torch.float32).view(1, 4, 4).repeat(2, 1, 1)
    t = torch.tensor([[0, 1, 2, 3], [0, 1, 2, 3]])
    out = tour_costs(c, t, torch.tensor([True, False]))
    assert out.tolist() == [1 + 6 + 11 + 12, 1 + 6 + 11]


# ---- PPO ---------------------------------------------------------------------------------

def test_ppo_update_on_a_tiny_batch_lowers_the_loss():
    cfg = TINY.replace(epochs=8, lr=3e-3)
    policy, critic = models(cfg)
    prep = batch(n=8, count=4)
    rng = np.random.default_rng(0)
    ro = collect(policy, critic, cfg, prep, [None, None, 2, None], rng,
                 torch.Generator().manual_seed(0))
    assert len(ro) == 16 and torch.all(ro.start[8:12] == 2)
    everything = torch.arange(len(ro))
    before, _ = ppo_loss(policy, critic, ro, everything, cfg)
    opt = torch.optim.Adam(list(policy.parameters()) + list(critic.parameters()), lr=cfg.lr)
    stats = ppo_update(policy, critic, opt, ro, cfg, torch.Generator().manual_seed(0))
    after, _ = ppo_loss(policy, critic, ro, everything, cfg)
    assert after.item() < before.item() - 1e-4
    assert set(stats) >= {"loss_pi", "loss_v", "entropy", "clip_frac"}


def test_shared_baseline_advantages_are_centred_per_tileset():
    policy, critic = models()
    prep = batch(n=8, count=4)
    ro = collect(policy, critic, TINY, prep, [None] * 4, np.random.default_rng(1),
                 torch.Generator().manual_seed(1))
    assert torch.allclose(ro.adv.view(4, 4).mean(1), torch.zeros(4), atol=1e-4)
    assert torch.allclose(ro.target, -ro.cost / 8)


def test_pure_variant_uses_the_critic_baseline_and_the_reward_as_critic_target():
    from solvers.rl.config import VARIANTS

    cfg = TINY.replace(**VARIANTS["pure"])
    assert not cfg.cost_bias and cfg.baseline == "critic" and cfg.critic_target == "reward"
    policy, critic = models(cfg)
    prep = batch(n=8, count=4)
    ro = collect(policy, critic, cfg, prep, [None] * 4, np.random.default_rng(1),
                 torch.Generator().manual_seed(1))
    assert torch.allclose(ro.target, -ro.cost)  # Eq. 9: b(O) regressed on r(pi|O) = -L
    adv = ro.target - ro.value  # Eq. 8: r(pi|O) - b(O), scaled by its spread
    assert torch.allclose(ro.adv, adv / (adv.std() + 1e-8), atol=1e-5)
    with pytest.raises(OptionError, match="critic_target"):
        TINY.replace(critic_target="per_step")


def test_pure_variant_is_registered_and_decodes_greedily():
    spec = SPECS["rl-ppo-pure"]
    assert spec.defaults["decode"] == "greedy" and spec.defaults["augment"] is False
    f, d = instance(12, seed=3)
    p = Problem(d, features=f)
    r = solve(p, "rl-ppo-pure", seed=0)
    assert sorted(r.order) == list(range(12))
    assert "best of 1 rollout" in r.message and "rl_ppo_pure.pt" in r.message
    cfg, _ = __import__("solvers.rl.infer", fromlist=["load_policy"]).load_policy(
        checkpoint.WEIGHTS_DIR / "rl_ppo_pure.pt")
    assert not cfg.cost_bias and cfg.baseline == "critic"


# ---- training ----------------------------------------------------------------------------

def test_curriculum_sizes():
    assert [curriculum_size([20, 50], s, 10) for s in (0, 4, 5, 9, 12)] == [20, 20, 50, 50, 50]


def _validation():
    feats, costs = sampler(np.random.default_rng(99), 3, 8)
    return Validation(feats, costs, np.array([c.sum() / 8 for c in costs]))


def test_short_training_run_checkpoints_and_resumes(tmp_path):
    out = tmp_path / "run.pt"
    seen = []
    rep = train(sampler, steps=3, cfg=TINY, curriculum=(6, 8), out=out,
                validation=_validation(), progress=seen.append)
    assert rep.step == 3 and out.is_file() and best_path(out).is_file()
    assert [s["n"] for s in seen] == [6, 6, 8]
    assert all(np.isfinite(s["cost"]) and s["gap"] is not None for s in seen)
    assert len(rep.history) == 3
    rep2 = train(sampler, steps=5, curriculum=(6, 8), out=out, resume=out)
    assert rep2.step == 5 and len(rep2.history) == 3
    with pytest.raises(SolverError, match="training state"):
        train(sampler, steps=6, resume=best_path(out))


def test_same_seed_same_training(tmp_path):
    states = []
    for k in range(2):
        torch.manual_seed(100 + k)  # the caller's global random state must not matter
        path = train(sampler, steps=2, cfg=TINY, curriculum=(7,), out=tmp_path / f"{k}.pt").out
        states.append(checkpoint.read(path)["policy"])
    for key in states[0]:
        assert torch.equal(states[0][key], states[1][key]), key
    other = train(sampler, steps=2, cfg=TINY.replace(seed=1), curriculum=(7,),
                  out=tmp_path / "other.pt").out
    assert not torch.equal(checkpoint.read(other)["policy"]["pointer.v"],
                           states[0]["pointer.v"])


def test_bad_sampler_output_is_an_error():
    with pytest.raises(SolverError, match="returned features"):
        train(lambda rng, c, n: sampler(rng, c, n + 1), steps=1, cfg=TINY, curriculum=(6,))


# ---- checkpoints -------------------------------------------------------------------------

def test_checkpoint_round_trip(tmp_path):
    policy, critic = models()
    path = checkpoint.save(tmp_path / "c.pt", config=TINY, policy=policy, critic=critic,
                           extra={"step": 7})
    cfg, p2, c2, doc = checkpoint.load_models(path, critic=True)
    assert cfg == TINY and doc["step"] == 7
    for a, b in zip(policy.state_dict().values(), p2.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    prep = batch()
    s = torch.zeros(4, dtype=torch.long)
    t1, _, _ = policy(prep.x, s, cost=prep.cost_in, greedy=True)
    t2, _, _ = p2(prep.x, s, cost=prep.cost_in, greedy=True)
    assert torch.equal(t1, t2) and torch.allclose(critic(prep.x), c2(prep.x))
    small = checkpoint.export(path, tmp_path / "s.pt")
    assert "critic" not in checkpoint.read(small) and small.stat().st_size < path.stat().st_size


def _errors(tmp_path):
    policy, _ = models()
    good = checkpoint.save(tmp_path / "good.pt", config=TINY, policy=policy)
    data = good.read_bytes()
    (tmp_path / "trunc.pt").write_bytes(data[: len(data) // 2])
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint at all")
    torch.save({"weights": 1}, tmp_path / "other.pt")
    torch.save(checkpoint.read(good) | {"version": 99, "config": TINY.to_dict()},
               tmp_path / "future.pt")
    torch.save(checkpoint.read(good) | {"config": TINY.replace(hidden=32).to_dict()},
               tmp_path / "mismatch.pt")
    torch.save(checkpoint.read(good) | {"config": TINY.to_dict() | {"colour": 1}},
               tmp_path / "badcfg.pt")
    return {"missing.pt": "no such file", "trunc.pt": "unreadable", "junk.pt": "unreadable",
            "other.pt": "not an rl-ppo checkpoint", "future.pt": "version 99",
            "mismatch.pt": "do not match", "badcfg.pt": "colour"}


def test_corrupt_truncated_and_mismatched_checkpoints_name_the_file(tmp_path):
    cases = _errors(tmp_path)
    for name, what in cases.items():
        path = tmp_path / name
        with pytest.raises(SolverError, match=what) as info:
            checkpoint.load_models(path)
        assert str(path) in str(info.value), name
    f, d = instance(8)
    with pytest.raises(SolverError, match="trunc.pt"):
        solve(Problem(d, features=f), "rl-ppo", weights=str(tmp_path / "trunc.pt"))


# ---- the registry entry ------------------------------------------------------------------

def test_registered_with_its_options():
    spec = SPECS["rl-ppo"]
    assert spec.needs_coords and spec.requires == "torch" and not spec.can_improve
    assert set(spec.defaults) == {"decode", "samples", "temperature", "augment", "weights",
                                 "threads"}
    assert checkpoint.DEFAULT_WEIGHTS.is_file()
    assert checkpoint.DEFAULT_WEIGHTS.stat().st_size < 5_000_000


@pytest.mark.parametrize("closed,start", [(True, None), (True, 4), (False, None), (False, 2)])
@pytest.mark.parametrize("decode", ["greedy", "sample", "multistart"])
def test_solve_variants(closed, start, decode):
    f, d = instance(11, seed=5)
    p = Problem(d, closed=closed, start=start, features=f)
    r = solve(p, "rl-ppo", decode=decode, samples=4, seed=2)
    assert sorted(r.order) == list(range(11))
    if start is not None:
        assert r.order[0] == start
    assert r.cost == pytest.approx(p.cost_of(r.order))
    assert "policy's own tour" in r.message and f"decode={decode}" in r.message


def test_more_decoding_is_never_worse_and_polish_is_reported_separately():
    f, d = instance(16, seed=8)
    p = Problem(d, features=f)
    greedy = solve(p, "rl-ppo", decode="greedy", augment=False).cost
    sampled = solve(p, "rl-ppo", decode="sample", samples=8, augment=False, seed=1).cost
    augmented = solve(p, "rl-ppo", decode="sample", samples=8, augment=True, seed=1)
    assert sampled <= greedy + 1e-9  # the greedy tour is among the candidates
    assert augmented.cost <= sampled + 1e-9  # turn 0 is decoded with the same seed first
    polished = solve(p, "rl-ppo+oropt", decode="sample", samples=8, seed=1)
    assert polished.cost <= augmented.cost + 1e-9
    assert "rl-ppo: policy's own tour" in polished.message and "oropt:" in polished.message


def test_tile_counts_it_was_not_trained_on_and_xy_only_features():
    for n in (4, 5, 70):
        f, d = instance(n, seed=n)
        r = solve(Problem(d, features=f), "rl-ppo", samples=2)
        assert sorted(r.order) == list(range(n))
    f, d = instance(12)
    r = solve(Problem(d, features=f[:, :2]), "rl-ppo", samples=2)
    assert sorted(r.order) == list(range(12))


def test_same_seed_same_tour_and_time_limit():
    f, d = instance(14, seed=3)
    p = Problem(d, features=f)
    a = solve(p, "rl-ppo", seed=4, samples=8)
    b = solve(p, "rl-ppo", seed=4, samples=8)
    assert a.order == b.order
    r = solve(p, "rl-ppo", time_limit=1e-6, samples=8)
    assert sorted(r.order) == list(range(14)) and "time limit" in r.message


@pytest.mark.parametrize("opts,match", [({"decode": "beam"}, "decode"),
                                        ({"samples": 0}, "samples"),
                                        ({"augment": "yes"}, "augment"),
                                        ({"temperature": 0}, "temperature"),
                                        ({"threads": 0}, "threads")])
def test_bad_options(opts, match):
    f, d = instance(8)
    with pytest.raises(OptionError, match=match):
        solve(Problem(d, features=f), "rl-ppo", **opts)


def test_needs_features():
    _, d = instance(8)
    with pytest.raises(ProblemError, match="coordinates"):
        solve(Problem(d), "rl-ppo")


def test_weights_option_uses_another_checkpoint(tmp_path):
    policy, _ = models()
    path = checkpoint.save(tmp_path / "tiny.pt", config=TINY, policy=policy)
    f, d = instance(9)
    r = solve(Problem(d, features=f), "rl-ppo", weights=str(path), samples=2)
    assert "tiny.pt" in r.message


# ---- the CLI -----------------------------------------------------------------------------

def test_cli_train(tmp_path, capsys):
    from htetran_opt.cli import main

    out = tmp_path / "cli.pt"
    rc = main(["train", "--tiles", "8", "--steps", "2", "--val-size", "2", "--pool", "2",
               "--out", str(out), "--quiet", "--set", "embed=16", "--set", "hidden=16",
               "--set", "instances=2", "--set", "group=2", "--set", "val_every=1"])
    assert rc == 0 and out.is_file()
    assert "trained 2/2 batches" in capsys.readouterr().out
    rc = main(["train", "--tiles", "8", "--steps", "1", "--out", str(out), "--quiet",
               "--set", "colour=1"])
    assert rc == 2 and "colour" in capsys.readouterr().err
