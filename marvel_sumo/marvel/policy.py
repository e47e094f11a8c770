"""`--policy marvel`: the trained MARVEL network as a `Policy` any engine can run.

Without a ``checkpoint`` option it uses the policy shipped for the scenario: ``NAME.pt`` in
``$MARVEL_POLICY_DIR`` (if set) and then in the project's ``policy/`` folder, where NAME is the
scenario's name and then its network's name. Decisions are argmax of π (paper §IV-B); with
``sample = true`` they are drawn from π with a generator seeded by the episode seed.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from marvel_sumo.engine.observation import Observation
from marvel_sumo.errors import MarvelError
from marvel_sumo.marvel.checkpoint import choice_features, load_model, model_setting
from marvel_sumo.marvel.embedding import make_embedding
from marvel_sumo.marvel.features import FeatureBuilder
from marvel_sumo.marvel.model import MarvelNet
from marvel_sumo.scenario.model import Scenario
from marvel_sumo.validate import ranged

log = logging.getLogger(__name__)


def limit_threads(threads: int) -> None:
    """torch's and the BLAS libraries' thread pools to ``threads`` (decisions are small: on a
    busy machine a 128×128 SVD in the embedding's Procrustes step took 1.4 s with two OpenBLAS
    threads and 12 ms with one)."""
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(threads)
    threadpool_limits(limits=threads)

#: The project's folder of shipped checkpoints (a sibling of the package).
SHIPPED = Path(__file__).resolve().parents[2] / "policy"


def policy_dirs() -> list[Path]:
    extra = os.environ.get("MARVEL_POLICY_DIR")
    return ([Path(extra)] if extra else []) + [SHIPPED]


def shipped_checkpoint(scenario: Scenario) -> Path:
    """The shipped checkpoint for ``scenario`` (by scenario name, then network name)."""
    names = [scenario.name, scenario.network.name]
    for directory in policy_dirs():
        for name in names:
            candidate = directory / f"{name}.pt"
            if candidate.is_file():
                return candidate
    raise MarvelError(f"no shipped MARVEL policy for scenario {scenario.name!r} (network "
                      f"{scenario.network.name!r}) in {', '.join(map(str, policy_dirs()))}; "
                      "pass --checkpoint FILE or train one with `marvel-sumo train`")


@dataclass
class MarvelPolicy:
    """The MARVEL policy.

    Args:
        checkpoint: a checkpoint file; empty = the shipped policy for the scenario.
        sample: draw from π instead of taking its argmax.
        threads: torch CPU threads (decisions are small; 1 is fastest per process).
        allow_other_network: run a checkpoint trained on another network (an error otherwise).
    """

    checkpoint: str = ""
    sample: bool = False
    threads: int = ranged(1, 1)
    allow_other_network: bool = False
    name: str = field(default="marvel", init=False)
    model: MarvelNet | None = field(default=None, init=False, repr=False)
    card: dict | None = field(default=None, init=False, repr=False)
    _loaded: str | None = field(default=None, init=False, repr=False)
    _builder: FeatureBuilder | None = field(default=None, init=False, repr=False)
    _embedding: object = field(default=None, init=False, repr=False)
    _generator: torch.Generator | None = field(default=None, init=False, repr=False)

    @staticmethod
    def check_options(options: dict) -> None:
        """Read a given checkpoint now, so a bad one is refused before any episode runs."""
        if options.get("checkpoint"):
            load_model(options["checkpoint"])

    @classmethod
    def from_model(cls, model: MarvelNet, card: dict, sample: bool = False) -> "MarvelPolicy":
        """A policy around an in-memory network (training, tests)."""
        policy = cls(sample=sample)
        policy._adopt(model, card, "<in memory>")
        return policy

    def _adopt(self, model: MarvelNet, card: dict, source: str) -> None:
        self.model, self.card, self._loaded = model, card, source
        m = card["model"]
        self._embedding = make_embedding(m["embedding"], m["dim"], m["embedding_seed"],
                                         model_setting(card, "embedding_starts"))
        self._builder = None

    def reset(self, scenario: Scenario, seed: int) -> None:
        limit_threads(self.threads)
        source = self.checkpoint or (self._loaded if self._loaded == "<in memory>" else
                                     str(shipped_checkpoint(scenario)))
        if source != self._loaded:
            model, card = load_model(source)
            self._adopt(model, card, source)
            trained_on = card.get("network")
            if trained_on and trained_on != scenario.network.name:
                if not self.allow_other_network:
                    raise MarvelError(f"{source}: trained on network {trained_on!r}, not "
                                      f"{scenario.network.name!r} (give --allow-other-network "
                                      "to run it anyway)")
                log.info("policy %s was trained on %s, runs on %s", source, trained_on,
                         scenario.network.name)
        if self._builder is None or not self._builder.serves(scenario):
            self._builder = FeatureBuilder(scenario, self._embedding,
                                           hops=self.card["model"]["layers"] + 1,
                                           choice_features=choice_features(self.card),
                                           dot_bins=model_setting(self.card, "dot_bins"))
        self._builder.reset(scenario, seed)
        if self.sample:
            self._generator = torch.Generator().manual_seed(int(seed) & ((1 << 63) - 1))

    def probabilities(self, obs: Observation) -> np.ndarray:
        """π(· | s) over ``obs.choices``."""
        with torch.inference_mode():
            return torch.softmax(self.model(self._builder.build(obs)), dim=0).numpy()

    def decide(self, obs: Observation) -> int:
        if len(obs.choices) == 1:
            return int(obs.choices[0])
        with torch.inference_mode():  # ~20 % less framework overhead than no_grad
            logits = self.model(self._builder.build(obs))
            if self.sample:
                index = int(torch.multinomial(torch.softmax(logits, 0), 1,
                                              generator=self._generator))
            else:
                index = int(torch.argmax(logits))
        return int(obs.choices[index])
