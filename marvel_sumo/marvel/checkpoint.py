"""Checkpoints: ``state_dict`` + a JSON model card, written atomically, read with weights_only.

A checkpoint file ``NAME.pt`` holds ``{"format", "state_dict", "card", "training"}``: tensors,
the model card as a JSON string, and (for ``--resume``) the optimiser state and progress. The
card is also written beside it as ``NAME.json`` for people to read. Both are written to
``*.partial`` first and moved into place with ``os.replace``.

Loading uses ``torch.load(..., weights_only=True)``: a file that carries pickled code or objects
beyond tensors and plain containers is refused with a `MarvelError` instead of being executed.
"""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path
from typing import Any

import torch

from marvel_sumo.errors import MarvelError
from marvel_sumo.marvel.model import MarvelNet

FORMAT = "marvel_sumo.checkpoint/1"


def _atomic(path: Path, write) -> None:
    partial = path.with_name(path.name + ".partial")
    write(partial)
    os.replace(partial, path)


def card_path(path: str | Path) -> Path:
    return Path(path).with_suffix(".json")


def save_checkpoint(path: str | Path, model: MarvelNet, card: dict[str, Any],
                    training: dict[str, Any] | None = None) -> None:
    """Write ``path`` (the weights, card and training state) and its ``.json`` card atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(card, indent=2, sort_keys=True)
    payload = {"format": FORMAT, "state_dict": model.state_dict(), "card": text,
               "training": training or {}}
    _atomic(path, lambda p: torch.save(payload, p))
    _atomic(card_path(path), lambda p: p.write_text(text + "\n", encoding="utf-8"))


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """The payload of a checkpoint with ``card`` parsed; refuses pickled code."""
    path = Path(path)
    if not path.is_file():
        raise MarvelError(f"{path}: no such checkpoint file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise MarvelError(f"{path}: refusing to load a checkpoint that carries pickled code or "
                          f"objects (only tensors and plain data are allowed): {reason}") from None
    except (OSError, RuntimeError, EOFError, ValueError) as exc:
        raise MarvelError(f"{path}: not a readable checkpoint: {exc}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise MarvelError(f"{path}: not a marvel_sumo checkpoint (expected format {FORMAT!r})")
    try:
        payload["card"] = json.loads(payload["card"])
        payload["card"]["model"]
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise MarvelError(f"{path}: the model card is missing or malformed: {exc}") from None
    return payload


def build_model(card: dict[str, Any]) -> MarvelNet:
    """An untrained `MarvelNet` with the architecture the card describes."""
    m = card["model"]
    return MarvelNet(node_dim=m["node_dim"], hidden=m["hidden"], heads=m["heads"],
                     layers=m["layers"], attention=m["attention"],
                     choice_dim=len(choice_features(card)))


def choice_features(card: dict[str, Any]) -> tuple[str, ...]:
    """The choice features a checkpoint was trained with (cards before the scout features list
    the first seven)."""
    from marvel_sumo.marvel.features import CHOICE_FEATURES
    return tuple(card["model"].get("choice_features", CHOICE_FEATURES[:7]))


def load_model(path: str | Path) -> tuple[MarvelNet, dict[str, Any]]:
    """The trained network (in eval mode) and its card."""
    payload = load_checkpoint(path)
    model = build_model(payload["card"])
    try:
        model.load_state_dict(payload["state_dict"])
    except (RuntimeError, KeyError) as exc:
        raise MarvelError(f"{path}: weights do not fit the architecture in its card: "
                          f"{str(exc).splitlines()[0]}") from None
    model.eval()
    return model, payload["card"]
