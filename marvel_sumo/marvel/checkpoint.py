"""Checkpoints: ``state_dict`` + a JSON model card, written atomically, read with weights_only.

A checkpoint file ``NAME.pt`` holds ``{"format", "state_dict", "card", "training"}``: tensors,
the model card as a JSON string, and (for ``--resume``) the optimiser state and progress. The
card is also written beside it as ``NAME.json`` for people to read. Both are written atomically
(`marvel_sumo.atomic`: a unique temporary in the same folder, then ``os.replace``).

Loading uses ``torch.load(..., weights_only=True)``: a file that carries pickled code or objects
beyond tensors and plain containers is refused with a `MarvelError` instead of being executed.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import torch

from marvel_sumo.atomic import write_text, write_with
from marvel_sumo.errors import MarvelError
from marvel_sumo.marvel.model import MarvelNet

FORMAT = "marvel_sumo.checkpoint/1"
_ZIP_MAGIC = b"PK\x03\x04"
#: The card's ``model`` fields: name -> (type, smallest value); every one must be present.
_MODEL_FIELDS = {"node_dim": (int, 1), "hidden": (int, 1), "heads": (int, 1), "layers": (int, 1),
                 "attention": (bool, None), "embedding": (str, None), "dim": (int, 1),
                 "embedding_seed": (int, 0)}
#: Fields later cards add, with the value every older card was trained with (fixed: it does
#: not follow later changes of `TrainConfig`'s defaults).
_OPTIONAL_MODEL_FIELDS = {"embedding_starts": (int, 1, 150), "dot_bins": (int, 1, 500)}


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
    write_with(path, lambda p: torch.save(payload, p))
    write_text(card_path(path), text + "\n")


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """The payload of a checkpoint with ``card`` parsed; refuses pickled code."""
    path = Path(path)
    if not path.is_file():
        raise MarvelError(f"{path}: no such checkpoint file")
    with open(path, "rb") as head:
        if head.read(4) != _ZIP_MAGIC:
            raise MarvelError(f"{path}: not a checkpoint (torch.save writes a zip archive; this "
                              "file is not one)")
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
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise MarvelError(f"{path}: the model card is missing or malformed: {exc}") from None
    _check_card(path, payload["card"])
    weights = payload.get("state_dict")
    if not isinstance(weights, dict) or not all(isinstance(t, torch.Tensor)
                                                for t in weights.values()):
        raise MarvelError(f"{path}: key 'state_dict' must map parameter names to tensors")
    for name, tensor in weights.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise MarvelError(f"{path}: weight {name!r} holds NaN or infinite values")
    return payload


def _check_card(path: Path, card: Any) -> None:
    """One clear error for a card whose ``model`` fields are missing or of the wrong kind."""
    model = card.get("model") if isinstance(card, dict) else None
    if not isinstance(model, dict):
        raise MarvelError(f"{path}: card key 'model' is missing or not a table")
    optional = {k: (kind, low) for k, (kind, low, default) in _OPTIONAL_MODEL_FIELDS.items()
                if k in model}
    for key, (kind, low) in {**_MODEL_FIELDS, **optional}.items():
        value = model.get(key)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)) or \
                (low is not None and value < low):
            wanted = {bool: "true or false", str: "a string"}.get(kind, f"a whole number >= {low}")
            raise MarvelError(f"{path}: card key 'model.{key}' must be {wanted}, got {value!r}")
    if model["hidden"] % model["heads"]:
        raise MarvelError(f"{path}: card key 'model.hidden' ({model['hidden']}) must be a "
                          f"multiple of 'model.heads' ({model['heads']})")


def build_model(card: dict[str, Any]) -> MarvelNet:
    """An untrained `MarvelNet` with the architecture the card describes."""
    m = card["model"]
    return MarvelNet(node_dim=m["node_dim"], hidden=m["hidden"], heads=m["heads"],
                     layers=m["layers"], attention=m["attention"],
                     choice_dim=len(choice_features(card)))


def model_setting(card: dict[str, Any], key: str) -> Any:
    """A card's optional ``model`` setting (`_OPTIONAL_MODEL_FIELDS`), its default when the
    card predates it."""
    return card["model"].get(key, _OPTIONAL_MODEL_FIELDS[key][2])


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
