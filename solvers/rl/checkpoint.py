"""Checkpoints: one torch file with a format tag, a version, the config and the weights.

A training checkpoint also holds the optimiser, the step, the curriculum and the random
states, so a run can resume. The shipped file (``weights/``) holds only what inference
needs. Every failure to read one is a ``SolverError`` that names the file.
"""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from ..errors import SolverError
from .config import PPOConfig
from .policy import Critic, PointerPolicy

FORMAT = "htetran-opt/rl-ppo"
VERSION = 1
WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
DEFAULT_WEIGHTS = WEIGHTS_DIR / "rl_ppo.pt"


def save(path: str | Path, *, config: PPOConfig, policy: PointerPolicy,
         critic: Critic | None = None, extra: dict[str, Any] | None = None) -> Path:
    """Write atomically (a temporary file, then rename); returns the path."""
    path = Path(path)
    if path.is_dir():
        raise SolverError(f"rl-ppo checkpoint {path}: is a folder, not a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SolverError(f"rl-ppo checkpoint {path}: cannot create its folder "
                          f"({exc.strerror})") from None
    doc: dict[str, Any] = {"format": FORMAT, "version": VERSION, "config": config.to_dict(),
                           "policy": policy.state_dict()}
    if critic is not None:
        doc["critic"] = critic.state_dict()
    if extra:
        doc.update(extra)
    tmp = path.with_name(path.name + ".tmp")
    try:
        torch.save(doc, tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:
        tmp.unlink(missing_ok=True)
        why = getattr(exc, "strerror", None) or str(exc).strip().splitlines()[0]
        raise SolverError(f"rl-ppo checkpoint {path}: cannot write it ({why})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read(path: str | Path) -> dict[str, Any]:
    """Load and check a checkpoint's header (tensors on the CPU)."""
    path = Path(path)
    if not path.is_file():
        raise SolverError(f"rl-ppo checkpoint {path}: no such file")
    try:
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, OSError, ValueError, pickle.UnpicklingError,
            zipfile.BadZipFile) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SolverError(f"rl-ppo checkpoint {path}: unreadable (truncated or not a torch "
                          f"file): {first}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise SolverError(f"rl-ppo checkpoint {path}: not an rl-ppo checkpoint "
                          f"(format tag {doc.get('format') if isinstance(doc, dict) else None!r}"
                          f", expected {FORMAT!r})")
    if doc.get("version") != VERSION:
        raise SolverError(f"rl-ppo checkpoint {path}: format version {doc.get('version')!r}, "
                          f"this code reads version {VERSION}")
    if "policy" not in doc or not isinstance(doc.get("config"), dict):
        raise SolverError(f"rl-ppo checkpoint {path}: missing 'policy' weights or 'config'")
    try:
        doc["config"] = PPOConfig.from_dict(doc["config"])
    except SolverError as exc:
        raise SolverError(f"rl-ppo checkpoint {path}: bad config: {exc}") from None
    return doc


def _load_state(module: torch.nn.Module, state: Any, path: Path, what: str) -> None:
    try:
        module.load_state_dict(state)
    except (RuntimeError, TypeError, KeyError, AttributeError) as exc:
        first = str(exc).strip().splitlines()[0]
        raise SolverError(f"rl-ppo checkpoint {path}: {what} weights do not match the "
                          f"network of its config: {first}") from None
    for name, tensor in module.state_dict().items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            bad = int((~torch.isfinite(tensor)).sum())
            raise SolverError(f"rl-ppo checkpoint {path}: {what} weight {name} holds {bad} "
                              "NaN or infinite value(s); the file is damaged or the training "
                              "diverged")


def load_models(path: str | Path, *, critic: bool = False
                ) -> tuple[PPOConfig, PointerPolicy, Critic | None, dict[str, Any]]:
    """(config, policy, critic or None, the whole document) from a checkpoint file."""
    path = Path(path)
    doc = read(path)
    cfg = doc["config"]
    pol = PointerPolicy(cfg)
    _load_state(pol, doc["policy"], path, "policy")
    cri = None
    if critic:
        cri = Critic(cfg)
        if "critic" in doc:
            _load_state(cri, doc["critic"], path, "critic")
    return cfg, pol, cri, doc


def export(src: str | Path, dst: str | Path = DEFAULT_WEIGHTS) -> Path:
    """Write the inference part of a checkpoint (config, policy, provenance) to ``dst``."""
    cfg, policy, _, doc = load_models(src)
    keep = {k: doc[k] for k in ("step", "steps", "curriculum", "wall_s", "best_gap", "history")
            if k in doc}
    return save(dst, config=cfg, policy=policy, extra=keep)
