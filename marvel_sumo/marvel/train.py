"""Training (paper Algorithm 1, eq. 15–21): online expert-augmented policy gradient.

Each episode puts a fresh mission on the network (from the training split of OD pairs: a random
team, a scout mission or a mirror mission, `marvel_sumo.scenario.missions`, in the shares of
``missions = "mixed"``; or the scenario's own team), runs it on the graph engine with every
robot driven by the network, and records at each decision with more than one choice:

- the expert's choice a* (by default the DOT-rollout teacher, `marvel_sumo.marvel.teacher`:
  DOT for the robot's own route, overruled by the team rollout where a teammate gains; or the
  team rollout alone, or the paper's one-step expert) — the cross-entropy target,
  L_CE = −log π(a* | s)                                                                (eq. 15);
- the executed choice a, drawn from π (or, with probability ``expert_mix`` decaying to 0 over
  the first half of training, the expert's choice: the "expert-augmented" rollouts);
- the team's sigmoid on-time surrogate Φ_team(s) = Σ_j λ_j S(z_j)·P_j            (eq. 17–18)
  and the reveal entropy Δ𝓗 of the step                                                (eq. 19).

The policy-gradient term uses the team SOTA J = Σ_j λ_j 1[arrival_j ≤ T_j] of the episode with
the surrogate as a state-dependent baseline and the reveal bonus, for on-policy steps only:

    A_t = J − Φ_team(s_t) − β·Δ𝓗_t,     L_PG = −A_t · log π(a_t | s_t)                (eq. 16, 20)
    L = w_CE · mean L_CE + w_PG · mean L_PG                                             (eq. 21)

Imitation is DAgger-style (Ross, Gordon & Bagnell, 2011): the expert labels the states the
*learner's own* rollouts visit, so the policy learns to recover from its own mistakes; the
expert's action is executed with probability β = ``expert_mix`` decaying to 0 (DAgger's β_i).

Adam, lr 1e-3 decayed ×0.95 every 100 epochs (an epoch = one update over ``batch`` episodes).
Checkpoints (state_dict + model card + optimiser state) are written every ``checkpoint_every``
episodes and at the end; ``resume`` continues from one.
"""

from __future__ import annotations

import dataclasses
import logging
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from torch.nn import functional as F

import marvel_sumo
from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation
from marvel_sumo.evaluate import Scoreboard, episode_seeds
from marvel_sumo.marvel.config import TrainConfig
from marvel_sumo.marvel.checkpoint import build_model, load_checkpoint, save_checkpoint
from marvel_sumo.marvel.embedding import make_embedding
from marvel_sumo.marvel.features import (CHOICE_FEATURES, EDGE_FEATURES, NODE_FEATURES,
                                         FeatureBuilder)
from marvel_sumo.marvel.policy import MarvelPolicy, limit_threads
from marvel_sumo.marvel.rollout import TeamRollout
from marvel_sumo.marvel.teacher import DotRollout
from marvel_sumo.scenario.missions import mission
from marvel_sumo.scenario.split import HELD_OUT, TRAIN
from marvel_sumo.policies.base import PolicySpec
from marvel_sumo.policies.team_dp import TeamDP
from marvel_sumo.policies.expert import (Expert, choice_values, reveal_entropy, robot_state,
                                         team_surrogate)
from marvel_sumo.scenario.model import Scenario

log = logging.getLogger(__name__)
_SEED_MASK = (1 << 63) - 1
_TRAIN_STREAM = 0x7EA1


@dataclass
class _Step:
    log_prob: torch.Tensor  # log π over the choices
    action: int
    target: int | None  # the expert's label (None: not asked, see `label_rate`)
    on_policy: bool
    potential: float
    reveal: float
    weight: float = 1.0  # of its cross-entropy term (`TrainConfig.departure_weight`)


@dataclass
class _Learner:
    """The policy the engine runs during training: the network, plus the expert's labels."""

    model: torch.nn.Module
    builder: FeatureBuilder
    expert: object
    mix: float = 0.0
    label_rate: float = 1.0
    departure_weight: float = 1.0
    label: bool = True  # ask the expert (False: no cross-entropy and no expert actions)
    name: str = "marvel-train"
    steps: list[_Step] = field(default_factory=list)
    rng: np.random.Generator | None = None
    generator: torch.Generator | None = None

    def reset(self, scenario: Scenario, seed: int) -> None:
        self.expert.reset(scenario, seed)
        self.builder.reset(scenario, seed)
        self.steps = []
        self.rng = np.random.default_rng([seed, _TRAIN_STREAM])
        self.generator = torch.Generator().manual_seed(int(seed) & _SEED_MASK)

    def decide(self, obs: Observation) -> int:
        choices = obs.choices
        if len(choices) == 1:
            return int(choices[0])
        log_prob = F.log_softmax(self.model(self.builder.build(obs)), dim=0)
        target = self._label(obs) if self.label else 0
        departed = self.label and bool(getattr(self.expert, "departed", False))
        if self.label and target is not None and self.rng.random() < self.mix:
            action, on_policy = target, False
        else:
            action = int(torch.multinomial(log_prob.detach().exp(), 1, generator=self.generator))
            on_policy = True
        s = obs.scenario
        self.steps.append(_Step(log_prob=log_prob, action=action, target=target,
                                weight=self.departure_weight if departed else 1.0,
                                on_policy=on_policy,
                                potential=team_surrogate(obs, self.builder.tables),
                                reveal=reveal_entropy(s, obs.knowledge.state,
                                                      int(s.network.head[choices[action]]))))
        return int(choices[action])


    def _label(self, obs: Observation) -> int | None:
        """The expert's choice (index into ``obs.choices``), asked only when information is at
        stake: an unknown edge on the deciding robot's route from some choice or on a
        teammate's route. Otherwise every route ahead is fixed and the expert's answer is the
        choice with the best Gaussian on-time chance, computed directly (what the rollout
        expert scores such a robot by). On large networks only a share ``label_rate`` of the
        decisions at stake is labelled (sparse DAgger), the rest learn from the policy
        gradient alone."""
        tables = self.builder.tables
        k = obs.knowledge
        s = obs.scenario
        heads = s.network.head[obs.choices]
        at_stake = bool((tables.get(obs.destination, k).log_p[heads] < 0).any())
        for j, robot in enumerate(s.robots):
            if at_stake:
                break
            if j != obs.robot and obs.team.status[j] not in (ARRIVED, FAILED):
                node, _ = robot_state(obs, j)
                at_stake = bool(tables.get(robot.destination, k).log_p[node] < 0)
        if not at_stake:
            settled = getattr(self.expert, "settled", None)
            if settled is not None:
                return int(np.flatnonzero(obs.choices == settled(obs))[0])
            return int(np.argmax(choice_values(obs, tables, "normal")))
        if self.rng.random() >= self.label_rate:
            return None
        return int(np.flatnonzero(obs.choices == self.expert.decide(obs))[0])


def _losses(steps: list[_Step], score: float, config: TrainConfig
            ) -> tuple[torch.Tensor | None, torch.Tensor | None]:
    """Sums of L_CE and L_PG over one episode's steps (eq. 15–20)."""
    if not steps:
        return None, None
    labelled = [-s.weight * s.log_prob[s.target] for s in steps if s.target is not None]
    ce = sum(labelled) if labelled else None
    pg_terms = [-(score - s.potential - config.entropy_weight * s.reveal) * s.log_prob[s.action]
                for s in steps if s.on_policy]
    return ce, (sum(pg_terms) if pg_terms else None)


def episode_seed(config: TrainConfig, episode: int) -> int:
    """World seed of training episode ``episode`` (disjoint from evaluation's ``(s << 32) | k``)."""
    return int(np.random.SeedSequence([config.seed, _TRAIN_STREAM, episode])
               .generate_state(2, np.uint64)[0]) & _SEED_MASK


def episode_team(config: TrainConfig, scenarios: Sequence[Scenario], episode: int) -> Scenario:
    """The team of training episode ``episode``."""
    if config.teams == "scenario":
        return scenarios[episode % len(scenarios)]
    seed = int(np.random.SeedSequence([config.seed, _TRAIN_STREAM, episode, 1])
               .generate_state(1)[0])
    return mission(scenarios[0], config.missions, seed, split=TRAIN, holdout=config.holdout,
                   robots=config.robots, tf=config.tf)


def model_card(config: TrainConfig, scenarios: Sequence[Scenario], node_dim: int,
               command: str, metrics: dict, episodes_done: int, wall_s: float,
               resumed_with: Sequence[str] = (), cpu_s: float = 0.0) -> dict:
    """The JSON model card; ``command`` started the run, ``resumed_with`` continued it.

    ``train_wall_s`` is wall time, ``train_cpu_s`` the process's CPU time (on a shared machine
    the honest measure of the work; both summed over resumed runs)."""
    return {
        "format": "marvel_sumo.model_card/1",
        "package_version": marvel_sumo.__version__,
        "command": command,
        "resumed_with": list(resumed_with),
        "network": scenarios[0].network.name,
        "scenarios": [s.name for s in scenarios] if config.teams == "scenario" else [],
        "config": {**dataclasses.asdict(config), "tf": list(config.tf)},
        "model": {"node_dim": node_dim, "hidden": config.hidden, "heads": config.heads,
                  "layers": config.layers, "attention": config.attention,
                  "embedding": config.embedding, "dim": config.dim,
                  "embedding_seed": config.seed, "embedding_starts": config.embedding_starts,
                  "dot_bins": config.dot_bins, "node_features": list(NODE_FEATURES),
                  "edge_features": list(EDGE_FEATURES),
                  "choice_features": list(CHOICE_FEATURES)},
        "seeds": {"training": config.seed, "evaluation": config.seed + 1},
        "schedule": training_schedule(config),
        "episodes_done": episodes_done,
        "train_wall_s": round(wall_s, 1),
        "train_cpu_s": round(cpu_s, 1),
        "metrics": metrics,
    }


def training_schedule(config: TrainConfig) -> dict:
    """What the model card states about the training distribution and the imitation schedule."""
    from marvel_sumo.scenario.missions import MIXED_SHARES

    missions = ("the scenario files' own teams" if config.teams == "scenario" else
                {"kind": config.missions, "rule": "marvel_sumo.scenario.missions",
                 "shares": MIXED_SHARES if config.missions == "mixed" else
                 {config.missions: 1.0},
                 "od_split": f"training split (holdout {config.holdout}; scout missions by "
                             "the scouted edge)"})
    return {
        "missions": missions,
        "expert": ("paper one-step" if config.expert == "paper" else
                   "team-dp, the exact Bayes-optimal team policy" if config.expert == "team-dp"
                   else f"{config.expert}, {config.expert_samples} worlds, {config.expert_scouts} "
                   "scout continuations"),
        "imitation": (f"DAgger: the expert labels the learner's own states ({config.label_rate:g}"
                      " of the decisions at stake); its action is executed with probability "
                      f"{config.expert_mix:g} decaying linearly to 0 at episode "
                      f"{config.episodes // 2}"
                      + (f"; labels where the teacher departs from DOT weigh "
                         f"{config.departure_weight:g}" if config.expert == "dot-rollout"
                         else "")),
        "policy_gradient": f"eq. 16-20, w_PG {config.pg_weight:g}, beta {config.entropy_weight:g}",
        "optimiser": f"Adam lr {config.lr:g} x{config.lr_decay:g} every {config.decay_every} "
                     f"updates of {config.batch} episodes",
        "init": config.init or "random",
    }


def make_expert(config: TrainConfig):
    if config.expert == "dot-rollout":
        return DotRollout(samples=config.expert_samples, scouts=config.expert_scouts)
    if config.expert == "rollout":
        return TeamRollout(samples=config.expert_samples, scouts=config.expert_scouts)
    if config.expert == "team-dp":
        return TeamDP()
    return Expert()


def evaluate_policy(policy, scenarios: Sequence[Scenario], config: TrainConfig) -> dict:
    """Team SOTA of ``policy`` (and of LET, for reference) on the evaluation episodes.

    Scenario teams: each scenario with ``eval_episodes`` common-random-number episodes. Random
    teams: ``eval_episodes`` episodes spread over 10 held-out random teams per budget factor
    and 10 held-out scout missions.
    """
    engine = GraphEngine()
    let = PolicySpec("let").build()
    seed = config.seed + 1
    if config.teams == "scenario":
        jobs = [(s, config.eval_episodes) for s in scenarios]
    else:
        base = scenarios[0]
        jobs = []
        per_team = max(1, config.eval_episodes // (10 * (len(config.tf) + 1)))
        for tf in config.tf:
            for t in range(10):
                team = mission(base, "random", 10_000 * t + 99, split=HELD_OUT,
                               holdout=config.holdout, robots=config.robots, tf=(tf,))
                jobs.append((team.with_robots(team.robots, name=f"{base.network.name}_tf{tf:g}"),
                             per_team))
        for t in range(10):
            scout = mission(base, "scout", 10_000 * t + 98, split=HELD_OUT,
                            holdout=config.holdout, robots=config.robots)
            jobs.append((scout.with_robots(scout.robots, name=f"{base.network.name}_scout"),
                         per_team))
    results: dict[str, dict] = {}
    for scenario, episodes in jobs:
        entry = results.setdefault(scenario.name, {"marvel": [], "let": [], "episodes": 0})
        for name, p in (("marvel", policy), ("let", let)):
            board = Scoreboard(scenario)
            for s in episode_seeds(seed, episodes):
                board.add(engine.run_episode(scenario, p, s))
            entry[name].append(board.team_sota * episodes)
        entry["episodes"] += episodes
    return {name: {"team_sota": sum(e["marvel"]) / e["episodes"],
                   "let_team_sota": sum(e["let"]) / e["episodes"], "episodes": e["episodes"]}
            for name, e in results.items()}


def train(scenarios: Sequence[Scenario], config: TrainConfig, output: str | Path,
          command: str = "", resume: bool = False, progress: bool = True) -> dict:
    """Train, checkpointing to ``output``; returns the final model card."""
    config.check()
    limit_threads(config.threads)
    output = Path(output)
    started_episode, wall_before, cpu_before, history = 0, 0.0, 0.0, {}
    resume_command, resumed = command, []
    torch.manual_seed(config.seed)
    embedding = make_embedding(config.embedding, config.dim, config.seed,
                               config.embedding_starts)
    builder = FeatureBuilder(scenarios[0], embedding, hops=config.layers + 1,
                             dot_bins=config.dot_bins)
    model = build_model({"model": {"node_dim": builder.node_dim, "hidden": config.hidden,
                                   "heads": config.heads, "layers": config.layers,
                                   "attention": config.attention,
                                   "choice_features": list(CHOICE_FEATURES)}})
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    if config.init and not resume:
        model.load_state_dict(_init_weights(config.init, model))
    if resume:
        payload = load_checkpoint(output)
        model.load_state_dict(payload["state_dict"])
        optimizer.load_state_dict(payload["training"]["optimizer"])
        started_episode = int(payload["training"]["episode"])
        wall_before = float(payload["card"].get("train_wall_s", 0.0))
        cpu_before = float(payload["card"].get("train_cpu_s", 0.0))
        history = payload["card"].get("metrics", {})
        previous = payload["card"]
        command = previous.get("command", "")
        resumed = [*previous.get("resumed_with", []), resume_command]
        log.info("resuming %s at episode %d", output, started_episode)
    learner = _Learner(model=model, builder=builder, expert=make_expert(config),
                       label_rate=config.label_rate, departure_weight=config.departure_weight)
    engine = GraphEngine()
    recent = deque(maxlen=100)
    loss_ema = None
    clock, cpu_clock = time.perf_counter(), time.process_time()
    bar = range(started_episode, config.episodes)
    if progress:
        from tqdm import tqdm
        bar = tqdm(bar, total=config.episodes, initial=started_episode, unit="ep",
                   desc=f"train {output.stem}", file=sys.stderr, dynamic_ncols=True,
                   mininterval=2.0, miniters=1)  # no dynamic miniters: the bar never stalls
    ce_sum, pg_sum, decisions = None, None, 0
    model.train()

    def checkpoint(episode: int, metrics: dict) -> dict:
        card = model_card(config, scenarios, builder.node_dim, command, metrics, episode,
                          wall_before + time.perf_counter() - clock, resumed,
                          cpu_before + time.process_time() - cpu_clock)
        save_checkpoint(output, model, card, {"episode": episode,
                                              "optimizer": optimizer.state_dict()})
        return card

    for episode in bar:
        scenario = episode_team(config, scenarios, episode)
        if not builder.serves(scenario):
            builder = FeatureBuilder(scenario, embedding, config.layers + 1, builder.tables,
                                     dot_bins=config.dot_bins)
            learner.builder = builder
        learner.mix = config.mix_at(episode)
        learner.label = config.ce_weight > 0 or learner.mix > 0
        result = engine.run_episode(scenario, learner, episode_seed(config, episode))
        recent.append(result.team_sota)
        ce, pg = _losses(learner.steps, result.team_sota, config)
        decisions += len(learner.steps)
        if ce is not None:
            ce_sum = ce if ce_sum is None else ce_sum + ce
        if pg is not None:
            pg_sum = pg if pg_sum is None else pg_sum + pg
        if (episode + 1) % config.batch == 0 and decisions:
            loss = sum(w * t for w, t in ((config.ce_weight, ce_sum), (config.pg_weight, pg_sum))
                       if t is not None and w > 0) / decisions
            if isinstance(loss, torch.Tensor):
                for group in optimizer.param_groups:
                    group["lr"] = config.lr_at((episode + 1) // config.batch)
                optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
                optimizer.step()
                value = float(loss.detach())
                loss_ema = value if loss_ema is None else 0.95 * loss_ema + 0.05 * value
            ce_sum, pg_sum, decisions = None, None, 0
        if progress:
            bar.set_postfix(on_time=f"{np.mean(recent):.3f}",
                            loss="-" if loss_ema is None else f"{loss_ema:.3f}",
                            mix=f"{learner.mix:.2f}")
        if (episode + 1) % config.checkpoint_every == 0 and episode + 1 < config.episodes:
            checkpoint(episode + 1, {**history, "train_on_time_last100": float(np.mean(recent))})
    if progress:
        bar.close()
    model.eval()
    wall = wall_before + time.perf_counter() - clock
    metrics = {**history, "train_on_time_last100": float(np.mean(recent)) if recent else
               history.get("train_on_time_last100"),
               "train_wall_s": round(wall, 1)}
    if config.eval_episodes:
        card = model_card(config, scenarios, builder.node_dim, command, metrics,
                          config.episodes, wall)
        metrics["evaluation"] = evaluate_policy(MarvelPolicy.from_model(model, card), scenarios,
                                                config)
    card = checkpoint(config.episodes, metrics)
    log.info("trained %s: %d episodes in %.0f s", output, config.episodes, wall)
    return card


def _init_weights(path: str, model: torch.nn.Module) -> dict:
    """The weights of checkpoint ``path`` to start from (``--init``: transfer from a policy
    trained on another network; the features are scale-free, so the architecture is the same
    on every network)."""
    from marvel_sumo.errors import MarvelError

    payload = load_checkpoint(path)
    mine = model.state_dict()
    theirs = payload["state_dict"]
    if set(theirs) != set(mine) or any(theirs[k].shape != mine[k].shape for k in mine):
        raise MarvelError(f"--init {path}: its architecture differs from this run's "
                          "(node dim, hidden size, heads, layers or features)")
    return theirs


def config_from(card: dict, overrides: dict) -> TrainConfig:
    """The config saved in a card, with ``overrides`` (e.g. more episodes) applied."""
    saved = dict(card["config"])
    saved["tf"] = tuple(saved["tf"])
    saved.update(overrides)
    return TrainConfig(**saved)

