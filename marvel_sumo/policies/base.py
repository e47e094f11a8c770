"""The `Policy` protocol (DESIGN §3) and the registry that names policies on the command line.

A policy is built from a name and options (``PolicySpec``), so a worker process can rebuild the
same policy from a picklable description. ``reset`` is called once per episode; ``decide``
returns one edge of ``obs.choices``. Policies may keep state between calls within an episode and
caches across episodes (for what does not depend on the episode).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, runtime_checkable

from marvel_sumo.engine.observation import Observation
from marvel_sumo.errors import MarvelError
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import check_fields


@runtime_checkable
class Policy(Protocol):
    name: str

    def reset(self, scenario: Scenario, seed: int) -> None: ...

    def decide(self, obs: Observation) -> int: ...


_REGISTRY: dict[str, Callable[..., Policy]] = {}
_SUMMARY: dict[str, str] = {}

#: Names the evaluator handles itself rather than through `decide` (they see the truth).
CLAIRVOYANT = "oracle"


def register(name: str, summary: str) -> Callable:
    """Class decorator: make a policy class selectable as ``--policy name``."""
    def wrap(factory: Callable[..., Policy]) -> Callable[..., Policy]:
        _REGISTRY[name] = factory
        _SUMMARY[name] = summary
        return factory
    return wrap


def register_lazy(name: str, summary: str, target: str) -> None:
    """Register ``"package.module:Factory"`` without importing it (keeps torch off the CLI path)."""
    _REGISTRY[name] = target  # type: ignore[assignment]
    _SUMMARY[name] = summary


def _factory(name: str) -> Callable[..., Policy]:
    factory = _REGISTRY[name]
    if isinstance(factory, str):
        module, _, attribute = factory.partition(":")
        factory = getattr(importlib.import_module(module), attribute)
        _REGISTRY[name] = factory
    return factory


def available() -> dict[str, str]:
    """Policy name -> one-line summary (the clairvoyant bound included)."""
    _load_builtin()
    return {**_SUMMARY, CLAIRVOYANT: "clairvoyant bound: knows every closure and its own costs"}


def _load_builtin() -> None:
    import marvel_sumo.policies.catalog  # noqa: F401  (registers the built-in policies)


_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def _coerce(value: str, target: Any) -> Any:
    if isinstance(target, bool):
        if value.lower() not in _TRUE + _FALSE:
            raise ValueError(value)
        return value.lower() in _TRUE
    if isinstance(target, int):
        return int(value)
    if isinstance(target, float):
        return float(value)
    return value


@dataclass(frozen=True)
class PolicySpec:
    """A policy by name with options (strings from ``--set KEY=VALUE`` are coerced)."""

    name: str
    options: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> dict[str, Any]:
        """The factory's keyword arguments, checked and coerced (one clear error if wrong)."""
        _load_builtin()
        if self.name == CLAIRVOYANT:
            if self.options:
                raise MarvelError(f"policy {CLAIRVOYANT!r} has no options")
            return {}
        if self.name not in _REGISTRY:
            raise MarvelError(f"unknown policy {self.name!r}; available: "
                              f"{', '.join(sorted(available()))}")
        defaults = _defaults(_factory(self.name))
        options = {}
        for key, value in self.options.items():
            if key not in defaults:
                raise MarvelError(f"policy {self.name!r} has no option {key!r}; options: "
                                  f"{', '.join(sorted(defaults)) or 'none'}")
            try:
                options[key] = _coerce(value, defaults[key]) if isinstance(value, str) else value
            except ValueError:
                raise MarvelError(f"policy {self.name!r}: option {key!r} expects a "
                                  f"{type(defaults[key]).__name__}, got {value!r}") from None
        factory = _factory(self.name)
        if dataclasses.is_dataclass(factory):
            options = check_fields(factory, options,
                                   lambda key: f"policy {self.name!r}: option {key!r}")
        if hasattr(factory, "check_options"):  # e.g. a checkpoint is read before any episode
            factory.check_options(options)
        return options

    def build(self) -> Policy:
        options = self.validate()
        return _factory(self.name)(**options)


def _defaults(factory: Callable) -> dict[str, Any]:
    if dataclasses.is_dataclass(factory):
        return {f.name: f.default for f in dataclasses.fields(factory) if f.init}
    return {name: p.default for name, p in inspect.signature(factory).parameters.items()}
