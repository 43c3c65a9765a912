"""``htetran-opt train``: train the RL-PPO pointer-network policy on random tilesets.

Training data are random tilesets of the project's own map generator and tiler
(``instances.random_tileset``) with the paper's energy matrix. Generating a tileset takes
tens of milliseconds, so a pool of tilesets (``--pool`` of them, each of 1.6x the largest
curriculum size) is generated once and a few are replaced every batch; each training
instance is the compact cluster of N tiles nearest a random tile of a pool tileset, with its
energy sub-matrix (the energy of a move depends only on its two tiles). The progress bar
(stderr) shows the mean rollout cost and the greedy policy's mean gap to ``nearest+oropt`` on
a fixed validation set of ``--val-size`` tilesets of ``--tiles`` tiles.
"""

from __future__ import annotations

import os
import sys

import numpy as np

import solvers
from htetran_opt.cli.options import add_command, add_quiet, add_seed, add_time_limit, parse_pairs

VAL_SEED = 10_000  # validation tilesets use seeds VAL_SEED + i (benchmarks use others)


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "train", "train the rl-ppo policy on random tilesets",
                    "Train the RL-PPO pointer network (paper §4) with PPO on random "
                    "tilesets; writes periodic checkpoints and a .best.pt beside --out.")
    p.add_argument("--tiles", type=int, required=True,
                   help="tile count of the validation set (and of training without "
                        "--curriculum)")
    p.add_argument("--steps", type=int, default=2000, help="batches in all (default 2000)")
    add_seed(p)
    p.add_argument("--out", default="rl_ppo.pt", help="checkpoint file (default rl_ppo.pt)")
    p.add_argument("--resume", default=None, metavar="CKPT",
                   help="continue from a checkpoint (default: start afresh)")
    p.add_argument("--init", default=None, metavar="WEIGHTS",
                   help="start a new run from these policy weights (shipped file or "
                        "checkpoint; fresh critic and optimiser, the file's network settings; "
                        "default: none)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--curriculum", default=None, metavar="N1,N2,...",
                   help="tile counts trained in turn, equal shares of the steps (e.g. 20,50; "
                        "default: --tiles only)")
    p.add_argument("--device", default=None, help="torch device (default: cuda if present, "
                                                  "else cpu)")
    p.add_argument("--val-size", type=int, default=32, help="validation tilesets (default 32)")
    p.add_argument("--pool", type=int, default=256, help="tilesets in the pool (default 256)")
    add_time_limit(p, None, "stop after this many seconds (with a checkpoint; default: no limit)")
    p.add_argument("--variant", default="shipped", choices=("shipped", "pure"),
                   help="shipped: the rl-ppo settings (cost prior, shared baseline); pure: the "
                        "paper's network as written (no cost prior, critic baseline b(O), "
                        "critic on r(pi|O)); --set overrides either (default shipped)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a PPOConfig setting, repeatable (e.g. --set epochs=2)")
    add_quiet(p, "no progress bar")


class TilesetPool:
    """A pool of random tilesets with their energy matrices; call it as the train sampler."""

    def __init__(self, seed: int, n_max: int, size: int = 256, refresh: int = 2,
                 profile: str = "paper"):
        from htetran_opt.model.energy import EnergyModel
        from htetran_opt.model.robot import load_robot

        self.model = EnergyModel.build(load_robot(), profile)
        self.rng = np.random.default_rng([seed, 1])
        self.n_pool = int(np.ceil(1.6 * n_max))
        self.refresh = refresh
        self.pool = [self._make() for _ in range(max(1, size))]

    def _make(self):
        from htetran_opt.instances import random_tileset

        tiles = random_tileset(self.rng, self.n_pool)
        return tiles.features(), self.model.matrix(tiles)

    def __call__(self, rng: np.random.Generator, count: int, n: int):
        if n > self.n_pool:
            raise solvers.OptionError(f"tile count {n} exceeds the pool's {self.n_pool}")
        for _ in range(self.refresh):
            self.pool[int(self.rng.integers(len(self.pool)))] = self._make()
        feats = np.empty((count, n, 4))
        costs = np.empty((count, n, n))
        for i, p in enumerate(rng.integers(len(self.pool), size=count)):
            f, c = self.pool[p]
            centre = int(rng.integers(len(f)))
            dist = np.linalg.norm(f[:, :2] - f[centre, :2], axis=1)
            keep = np.sort(np.argsort(dist, kind="stable")[:n])
            feats[i] = f[keep]
            costs[i] = c[np.ix_(keep, keep)]
        return feats, costs


def validation_set(n: int, size: int, profile: str = "paper"):
    """``size`` tilesets of ``n`` tiles (seeds VAL_SEED + i) and their nearest+oropt costs."""
    from htetran_opt.instances import random_tileset
    from htetran_opt.model.energy import EnergyModel
    from htetran_opt.model.robot import load_robot
    from solvers.rl.train import Validation

    model = EnergyModel.build(load_robot(), profile)
    feats, costs, ref = [], [], []
    for i in range(size):
        tiles = random_tileset(VAL_SEED + i, n)
        c = model.matrix(tiles)
        feats.append(tiles.features())
        costs.append(c)
        ref.append(solvers.solve(solvers.Problem(c), "nearest+oropt").cost)
    return Validation(np.stack(feats), np.stack(costs), np.array(ref), True, "nearest+oropt")


def _settings(pairs: list[str]) -> dict:
    return parse_pairs(pairs, "--set")


def _curriculum(text: str | None, tiles: int) -> list[int]:
    if text is None:
        return [tiles]
    try:
        sizes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise solvers.OptionError(
            f"--curriculum: expected comma-separated tile counts, got {text!r}") from None
    if not sizes:
        raise solvers.OptionError(f"--curriculum: no tile counts in {text!r}")
    return sizes


def check_train_args(args) -> None:
    """Refuse, before any work, values that would fail or be ignored after training."""
    import math
    from pathlib import Path

    from htetran_opt.errors import HtetranError

    for flag, value, low in (("--steps", args.steps, 1), ("--threads", args.threads, 1),
                             ("--pool", args.pool, 1), ("--val-size", args.val_size, 0)):
        if value < low:
            raise HtetranError(f"{flag}: expected an integer >= {low}, got {value}")
    limit = args.time_limit
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise HtetranError(f"--time-limit: expected a positive number of seconds, got {limit:g}")
    out = Path(args.out)
    if out.is_dir():
        raise HtetranError(f"--out {out}: is a folder; give the checkpoint's file name, e.g. "
                           f"{out / 'rl_ppo.pt'}")
    parent = out.parent if str(out.parent) else Path(".")
    if parent.exists() and not (parent.is_dir() and os.access(parent, os.W_OK)):
        raise HtetranError(f"--out {out}: cannot write into {parent}")
    _check_device(args.device)
    if args.resume is not None and args.init is not None:
        raise HtetranError("--init and --resume: give one (--resume continues a run, --init "
                           "starts a new one from a policy's weights)")
    if args.init is not None and not Path(args.init).is_file():
        raise HtetranError(f"--init {args.init}: no such file")
    if args.resume is not None and args.set:
        _check_resume_settings(args.resume, _settings(args.set))
    if args.init is not None and args.set:
        _check_init_settings(args.init, _settings(args.set))


def _check_device(device: str | None) -> None:
    import torch

    from htetran_opt.errors import HtetranError

    if device is None:
        return
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError) as exc:
        raise HtetranError(f"--device {device!r}: not a torch device "
                           f"({str(exc).splitlines()[0]})") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise HtetranError(f"--device {device}: no CUDA device is available here "
                           "(use --device cpu)")
    try:
        torch.zeros(1, device=dev)
    except (RuntimeError, AssertionError, ValueError) as exc:
        raise HtetranError(f"--device {device}: cannot use it "
                           f"({str(exc).strip().splitlines()[0]})") from None


def _check_kept_settings(path: str, settings: dict, keys, why: str, fix: str) -> None:
    """Refuse a ``--set`` whose value differs from the config saved in ``path`` where the
    file's value is kept (``keys``; None: every saved setting but ``threads``): it would be
    silently dropped. ``why`` and ``fix`` word the one-line error."""
    from htetran_opt.errors import HtetranError
    from solvers.rl import checkpoint

    saved = checkpoint.read(path)["config"].to_dict()
    kept = set(saved) - {"threads"} if keys is None else set(keys)
    for key, value in settings.items():
        if key in kept and saved[key] != value:
            raise HtetranError(f"--set {key}={value!r}: {why} {path} ({key} = "
                               f"{saved[key]!r}); {fix}")


def _check_resume_settings(resume: str, settings: dict) -> None:
    _check_kept_settings(resume, settings, None, "a resumed run keeps the settings of its "
                         "checkpoint", "drop --set or start a new run")


def _check_init_settings(init: str, settings: dict) -> None:
    """A run started from saved weights keeps their network's shape."""
    from solvers.rl.config import NETWORK_KEYS

    _check_kept_settings(init, settings, NETWORK_KEYS, "a run started with --init keeps the "
                         "network of", "drop --set or train a new network without --init")


def run(args) -> int:
    import importlib.util

    if importlib.util.find_spec("torch") is None:
        raise solvers.MissingDependencyError(
            "htetran-opt train needs torch: pip install 'htetran-opt[rl]'")
    from solvers.rl.config import VARIANTS, PPOConfig
    from solvers.rl.train import train

    if args.tiles < 4:
        raise solvers.OptionError(f"--tiles: expected at least 4, got {args.tiles}")
    curriculum = _curriculum(args.curriculum, args.tiles)
    cfg = PPOConfig.from_dict(PPOConfig().to_dict() | VARIANTS[args.variant]
                              | {"seed": args.seed, "threads": args.threads}
                              | _settings(args.set))
    check_train_args(args)  # before the pool and the validation set take their minutes
    log = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    log(f"train: generating a pool of {args.pool} tilesets and {args.val_size} validation "
        f"tilesets of {args.tiles} tiles ...")
    pool = TilesetPool(args.seed, max(curriculum + [args.tiles]), args.pool)
    val = validation_set(args.tiles, args.val_size) if args.val_size > 0 else None
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=args.steps, file=sys.stderr, unit="batch", dynamic_ncols=True)

    def progress(info: dict) -> None:
        if bar is None:
            return
        bar.n = info["step"]
        gap = info["gap"]
        bar.set_postfix(n=info["n"], cost=f"{info['cost']:.2f}",
                        reward=f"{info['reward_per_tile']:.3f}",
                        gap="-" if gap is None else f"{100 * gap:.2f}%",
                        best="-" if info["best_gap"] is None else f"{100 * info['best_gap']:.2f}%",
                        refresh=False)
        bar.refresh()

    try:
        report = train(pool, steps=args.steps, cfg=cfg, curriculum=curriculum, out=args.out,
                       resume=args.resume, init=args.init, validation=val, progress=progress,
                       device=args.device, threads=args.threads, time_limit_s=args.time_limit)
    finally:
        if bar is not None:
            bar.close()
    best = "-" if report.best_gap is None else f"{100 * report.best_gap:.2f} %"
    print(f"trained {report.step}/{report.steps} batches in {report.wall_s:.0f} s; best "
          f"greedy gap to nearest+oropt on {args.val_size} x {args.tiles} tiles: {best}")
    print(f"wrote {report.out}" + (f", {report.best_out}" if report.best_out else ""))
    return 0
