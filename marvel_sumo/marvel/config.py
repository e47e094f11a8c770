"""`TrainConfig`: every setting a training run depends on (torch-free, so the CLI can list it)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from marvel_sumo.errors import MarvelError
from marvel_sumo.validate import SEED_LIMIT, check_fields, ranged


#: The teachers training can imitate (`marvel_sumo.marvel.train.make_expert`).
EXPERTS = ("dot-rollout", "rollout", "team-dp", "paper")


@dataclass
class TrainConfig:
    """Everything a training run depends on (saved in the model card)."""

    episodes: int = ranged(2000, 1)   # training episodes
    batch: int = ranged(4, 1)         # episodes per update (an "epoch" of the lr schedule)
    lr: float = ranged(1e-3, 0, 1, low_open=True)  # Adam learning rate
    lr_decay: float = ranged(0.95, 0, 1, low_open=True)  # lr factor ...
    decay_every: int = ranged(100, 1) # ... every this many epochs
    ce_weight: float = ranged(1.0, 0) # w_CE: cross-entropy to the expert (0 = ablation)
    pg_weight: float = ranged(1.0, 0) # w_PG: policy-gradient term
    # β of the reveal bonus −β·Δ𝓗 (0 = "no entropy" ablation)
    entropy_weight: float = ranged(0.05, 0)
    # "dot-rollout" (DOT overruled by team rollouts), "rollout" (team rollouts), "team-dp" (the
    # exact Bayes-optimal team policy, small scenarios only) or "paper" (one-step lookahead)
    expert: str = "dot-rollout"
    expert_samples: int = ranged(24, 1)  # sampled worlds per rollout-expert decision
    expert_scouts: int = ranged(1, 0)  # scout continuations of the rollout expert
    # cross-entropy weight of the labels where the dot-rollout teacher departs from DOT (rare
    # decisions where the team gains; weight 1 lets "follow DOT" drown them)
    departure_weight: float = ranged(10.0, 0)
    # share of the decisions at stake the expert labels
    label_rate: float = ranged(1.0, 0, 1, low_open=True)
    expert_mix: float = ranged(0.5, 0, 1)  # initial chance that the expert's choice is executed
    teams: str = "random"             # "random" (fresh mission per episode) or "scenario"
    missions: str = "mixed"           # kind of the fresh missions: random|scout|mirror|mixed
    robots: int = ranged(2, 1)        # team size of random teams
    # budget factors of the high-priority robot
    tf: tuple[float, ...] = ranged((0.95, 1.0, 1.05), 0, low_open=True)
    holdout: float = ranged(0.2, 0, 1, high_open=True)  # fraction of OD pairs kept out of training
    embedding: str = "incremental"    # "incremental"|"adaptive" (the method) or "node2vec"
    dim: int = ranged(128, 1)         # embedding dimension
    # incremental embedding: Dijkstra-chain start nodes per destination in an update's corpus
    embedding_starts: int = ranged(150, 1)
    # the DOT features' time grid: at most this many bins (DOT's own default is 500)
    dot_bins: int = ranged(500, 1)
    hidden: int = ranged(128, 1)      # model dimension
    heads: int = ranged(8, 1)         # attention heads
    layers: int = ranged(2, 1)        # message-passing layers
    attention: bool = True            # GAT (True) or GCN layers (ablation)
    seed: int = ranged(0, 0, SEED_LIMIT)  # seeds teams, worlds, sampling and initial weights
    init: str = ""                    # start from this checkpoint's weights (transfer)
    checkpoint_every: int = ranged(200, 1)  # episodes between checkpoints
    threads: int = ranged(1, 1)       # torch CPU threads
    eval_episodes: int = ranged(1000, 0)  # episodes of the closing evaluation (0 = none)

    def check(self) -> None:
        check_fields(TrainConfig, dataclasses.asdict(self),
                     lambda name: f"option --{name.replace('_', '-')}")
        if self.hidden % self.heads:
            raise MarvelError(f"option --hidden ({self.hidden}) must be a multiple of --heads "
                              f"({self.heads})")
        if self.expert not in EXPERTS:
            raise MarvelError(f"expert must be one of {', '.join(EXPERTS)}, got "
                              f"{self.expert!r}")
        if self.teams not in ("random", "scenario"):
            raise MarvelError(f"teams must be 'random' or 'scenario', got {self.teams!r}")
        if self.expert == "team-dp" and self.teams != "scenario":
            raise MarvelError("expert team-dp (the exact team program) needs scenario files of "
                              "small scenarios, e.g. scenarios/illustrative_b_first.toml; on a "
                              "network's fresh missions use dot-rollout or rollout")
        if self.missions not in ("random", "scout", "mirror", "mixed"):
            raise MarvelError("missions must be one of random, scout, mirror, mixed, got "
                              f"{self.missions!r}")
        if self.episodes < 1 or self.batch < 1:
            raise MarvelError("episodes and batch must be at least 1")
        if not 0 < self.label_rate <= 1:
            raise MarvelError(f"label_rate must be in (0, 1], got {self.label_rate}")
        if self.ce_weight <= 0 and self.pg_weight <= 0:
            raise MarvelError("at least one of ce_weight and pg_weight must be positive")

    def lr_at(self, epoch: int) -> float:
        return self.lr * self.lr_decay ** (epoch // self.decay_every)

    def mix_at(self, episode: int) -> float:
        return self.expert_mix * max(0.0, 1.0 - episode / max(1, self.episodes // 2))
