"""`TrainConfig`: every setting a training run depends on (torch-free, so the CLI can list it)."""

from __future__ import annotations

from dataclasses import dataclass

from marvel_sumo.errors import MarvelError


@dataclass
class TrainConfig:
    """Everything a training run depends on (saved in the model card)."""

    episodes: int = 2000              # training episodes
    batch: int = 4                    # episodes per update (an "epoch" of the lr schedule)
    lr: float = 1e-3                  # Adam learning rate
    lr_decay: float = 0.95            # lr factor ...
    decay_every: int = 100            # ... every this many epochs
    ce_weight: float = 1.0            # w_CE: cross-entropy to the expert (0 = ablation)
    pg_weight: float = 1.0            # w_PG: policy-gradient term
    entropy_weight: float = 0.05      # β of the reveal bonus −β·Δ𝓗 (0 = "no entropy" ablation)
    expert: str = "rollout"           # "rollout" (team rollouts) or "paper" (one-step lookahead)
    expert_samples: int = 24          # sampled worlds per rollout-expert decision
    expert_scouts: int = 1            # scout continuations of the rollout expert
    label_rate: float = 1.0           # share of the decisions at stake the expert labels
    expert_mix: float = 0.5           # initial chance that the expert's choice is executed
    teams: str = "random"             # "random" (fresh mission per episode) or "scenario"
    missions: str = "mixed"           # kind of the fresh missions: random|scout|mirror|mixed
    robots: int = 2                   # team size of random teams
    tf: tuple[float, ...] = (0.95, 1.0, 1.05)  # budget factors of the high-priority robot
    holdout: float = 0.2              # fraction of OD pairs kept out of training
    embedding: str = "incremental"    # "incremental"|"adaptive" (the method) or "node2vec"
    dim: int = 128                    # embedding dimension
    hidden: int = 128                 # model dimension
    heads: int = 8                    # attention heads
    layers: int = 2                   # message-passing layers
    attention: bool = True            # GAT (True) or GCN layers (ablation)
    seed: int = 0                     # seeds teams, worlds, sampling and initial weights
    init: str = ""                    # start from this checkpoint's weights (transfer)
    checkpoint_every: int = 200       # episodes between checkpoints
    threads: int = 1                  # torch CPU threads
    eval_episodes: int = 1000         # episodes of the closing evaluation (0 = none)

    def check(self) -> None:
        if self.expert not in ("rollout", "paper"):
            raise MarvelError(f"expert must be 'rollout' or 'paper', got {self.expert!r}")
        if self.teams not in ("random", "scenario"):
            raise MarvelError(f"teams must be 'random' or 'scenario', got {self.teams!r}")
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
