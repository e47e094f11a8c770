"""`MarvelParallelEnv`: a PettingZoo ``ParallelEnv`` over the graph or the SUMO engine.

One agent per robot, named by the robot's id. The episode is the engine's own, run unchanged
(`marvel_sumo.env.bridge`), so everything DESIGN §1 says holds: the reveal rule, shared team
knowledge, closures and travel-time draws by common random numbers.

**Who acts.** A step is one decision: the agent whose robot stands at a decision point (a node in
the graph engine; the lookahead point before the junction in SUMO) acts, and every other agent's
action is ignored (``infos[agent]["acting"]`` says which one acts; its ``action_mask`` is the
only non-zero one). When several robots reach nodes at the same instant, the engine's rule holds:
all of them reveal first, then they decide one after another in team order, one step each, with
no time passing, so each sees its teammates' choices made before it, exactly as in ``evaluate``.

**Actions.** ``Discrete(D)``, D the network's largest out-degree: action a takes the a-th
out-edge of the robot's node (``observation["out_edges"][a]``). ``infos[agent]["action_mask"]``
(int8, length D) marks the open ones the robot may take (zones only from the origin; in SUMO,
only the turns the current lane allows). A masked-out action of the acting agent is an error.

**Observations.** `marvel_sumo.env.observations` documents the Dict layout.

**Rewards.** ``reward="on_time"`` (default): λ_i·1[arrival_i ≤ T_i] at the step robot i's mission
ends (arrival, late arrival, or failure); ``"surrogate"``: the paper's per-step surrogate as
potential-based shaping (`marvel_sumo.env.rewards`). An agent *terminates* when its mission ends
(a robot still travelling at ``2·T_i``, or after ``4·|V|`` decisions, fails: a termination too,
since it is the engine's rule); the environment never truncates.

**Seeds.** ``reset(seed=k)`` plays episode k of ``evaluate --seed s`` (``s`` the environment's
``evaluation_seed``, default 0): episode seed ``(s << 32) | k``, so the closures, every travel
time and, in SUMO, SUMO's own seed are those of that evaluation episode. ``reset()`` without a
seed plays the next episode (k + 1; k = 0 first), so consecutive resets walk the evaluation's
episodes in order. ``env.result`` holds the finished episode's `EpisodeResult`, and
``env.decision`` the pending engine `Observation` (for driving the project's own policies).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from marvel_sumo.engine.graph import GraphEngine
from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.engine.observation import ARRIVED, FAILED, Observation, TeamView
from marvel_sumo.engine.result import EpisodeResult
from marvel_sumo.env.bridge import EpisodeBridge
from marvel_sumo.env.observations import Observer, observation_space
from marvel_sumo.env.rewards import REWARDS, Reward
from marvel_sumo.errors import MarvelError
from marvel_sumo.evaluate import episode_seeds
from marvel_sumo.scenario.model import Scenario

ENGINES = ("graph", "sumo")
_EPISODES = 1 << 32


def make_engine(engine, options: dict | None = None):
    """``"graph"`` / ``"sumo"`` (with the engine's keyword options), or an engine object as is."""
    options = dict(options or {})
    if engine == "graph":
        return GraphEngine(**options)
    if engine == "sumo":
        from marvel_sumo.engine.sumo import SumoEngine
        return SumoEngine(**{**options, "workers": 1})
    if isinstance(engine, str):
        raise MarvelError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if options:
        raise MarvelError("engine_options apply to an engine given by name only")
    return engine


class MarvelParallelEnv(ParallelEnv):
    """The team mission of ``scenario`` as a PettingZoo parallel environment.

    Args:
        scenario: a `Scenario`, or a scenario file (TOML).
        engine: ``"graph"`` (default), ``"sumo"``, or an engine object with ``run_episode``.
        engine_options: keyword options of the engine (e.g. ``{"bundle": "sf_bundle"}``).
        reward: ``"on_time"`` (default), ``"surrogate"``, or a `Reward` object.
        evaluation_seed: s in the episode seed ``(s << 32) | k`` of ``reset(seed=k)``.
    """

    metadata = {"name": "marvel_sumo_v0", "render_modes": []}

    def __init__(self, scenario: Scenario | str | Path, engine="graph",
                 engine_options: dict | None = None, reward: str | Reward = "on_time",
                 evaluation_seed: int = 0) -> None:
        if not isinstance(scenario, Scenario):
            from marvel_sumo.scenario import load_scenario
            scenario = load_scenario(scenario)
        if isinstance(reward, str):
            if reward not in REWARDS:
                raise MarvelError(f"unknown reward {reward!r}; choose one of "
                                  f"{', '.join(REWARDS)}")
            reward = REWARDS[reward]()
        self.scenario = scenario
        self.engine = make_engine(engine, engine_options)
        self.reward = reward
        self.evaluation_seed = int(evaluation_seed)
        self.possible_agents = [r.id for r in scenario.robots]
        self.agents: list[str] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._observer = Observer(scenario)
        self._observation_space = observation_space(scenario)
        self._action_space = spaces.Discrete(self._observer.degree)
        self._bridge: EpisodeBridge | None = None
        self._episode = -1
        self.episode_seed: int | None = None
        self.decision: Observation | None = None
        self.result: EpisodeResult | None = None

    # -- spaces ------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Dict:
        """The same `Dict` space object for every agent (layout: `observations`)."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Discrete:
        """The same ``Discrete(D)`` object for every agent."""
        return self._action_space

    # -- episodes ----------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Starts episode ``seed`` (or the next one); returns ``(observations, infos)``.

        ``options`` is accepted for the PettingZoo signature and unused.
        """
        self.close()
        k = self._episode + 1 if seed is None else int(seed)
        if not 0 <= k < _EPISODES:
            raise ValueError(f"seed must be an episode number in [0, 2**32), got {seed}")
        self._episode = k
        self.episode_seed = next(iter(episode_seeds(self.evaluation_seed, 1, start=k)))
        if seed is not None:
            self._action_space.seed(seed)
        self.agents = self.possible_agents[:]
        self.result = None
        self._knowledge, self._team = Knowledge(self.scenario.p), TeamView(self.scenario)
        self._seen_engine_view = False
        self._bridge = EpisodeBridge(self.engine, self.scenario, self.episode_seed)
        self._advance(self._bridge.start())
        self.reward.reset(self.scenario, self.decision)
        return ({a: self._observe(a) for a in self.agents},
                {a: self._info(a) for a in self.agents})

    def step(self, actions: dict):
        """The acting agent's action moves its robot; the episode runs to the next decision."""
        if not self.agents:
            raise RuntimeError("the episode is over: call reset()")
        if self.decision is not None:
            agent = self.possible_agents[self.decision.robot]
            if agent not in actions:
                raise ValueError(f"agent {agent!r} is at a decision point and must act")
            self._advance(self._bridge.act(self._edge(agent, actions[agent])))
        agents = self.agents
        outcome = {a: self._outcome(self._index[a]) for a in agents}
        rewards = {a: float(self.reward(self._index[a], outcome[a], self.decision))
                   for a in agents}
        terminations = {a: outcome[a] is not None for a in agents}
        truncations = dict.fromkeys(agents, False)
        observations = {a: self._observe(a) for a in agents}
        infos = {a: self._info(a, outcome[a]) for a in agents}
        self.agents = [a for a in agents if not terminations[a]]
        return observations, rewards, terminations, truncations, infos

    def close(self) -> None:
        """Abandons the episode under way, if any (a SUMO simulation is closed)."""
        if self._bridge is not None:
            self._bridge.close()
            self._bridge = None

    # -- helpers -----------------------------------------------------------------------------
    def action_mask(self, agent: str) -> np.ndarray:
        """int8 over the D actions: 1 for the open out-edges the acting robot may take."""
        mask = np.zeros(self._observer.degree, dtype=np.int8)
        d = self.decision
        if d is not None and self.possible_agents[d.robot] == agent:
            mask[:] = np.isin(self._observer.out_edges(d.node), d.choices)
        return mask

    def _edge(self, agent: str, action) -> int:
        a = int(action)
        mask = self.action_mask(agent)
        if not 0 <= a < len(mask) or not mask[a]:
            raise ValueError(f"agent {agent!r}: action {action} is not an open out-edge of its "
                             f"node (action_mask {mask.tolist()})")
        return int(self._observer.out_edges(self.decision.node)[a])

    def _advance(self, item: Observation | EpisodeResult) -> None:
        if isinstance(item, EpisodeResult):
            self.decision, self.result = None, item
            self._bridge = None
            if not self._seen_engine_view:
                self._settle(item)
        else:
            self.decision = item
            self._knowledge, self._team = item.knowledge, item.team
            self._seen_engine_view = True

    def _settle(self, result: EpisodeResult) -> None:
        """Rebuilds the final team view from the result when no robot ever decided."""
        for outcome in result.robots:
            i = outcome.robot
            self._team.node[i], self._team.next_node[i] = outcome.path[-1], -1
            self._team.status[i] = ARRIVED if outcome.arrival_time is not None else FAILED
            if outcome.arrival_time is not None:
                self._team.since[i] = outcome.arrival_time

    def _outcome(self, i: int) -> bool | None:
        """None while robot i is under way; else whether it arrived within its budget."""
        if self.result is not None:
            return bool(self.result.robots[i].on_time)
        status = self._team.status[i]
        if status == ARRIVED:
            return bool(self._team.since[i] <= self.scenario.robots[i].budget)
        return False if status == FAILED else None

    def _now(self) -> float:
        if self.decision is not None:
            return float(self.decision.time)
        return float(max(self._team.since, default=0.0))

    def _observe(self, agent: str) -> dict[str, np.ndarray]:
        i = self._index[agent]
        acting = self.decision is not None and self.decision.robot == i
        return self._observer.observe(i, self._knowledge, self._team, self._now(), acting)

    def _info(self, agent: str, outcome: bool | None = None) -> dict:
        i = self._index[agent]
        info = {"action_mask": self.action_mask(agent),
                "acting": self.decision is not None and self.decision.robot == i,
                "episode_seed": self.episode_seed}
        if outcome is not None:
            info["on_time"] = outcome
            if self.result is not None:
                info["failure"] = self.result.robots[i].failure
        return info


def parallel_env(scenario, **kwargs) -> MarvelParallelEnv:
    """PettingZoo's factory convention: ``parallel_env("sf.toml", engine="sumo")``."""
    return MarvelParallelEnv(scenario, **kwargs)
