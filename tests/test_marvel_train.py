"""MARVEL training: it measurably learns, checkpoints resume, the CLI works, shipped behaviour."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from marvel_sumo.cli import main
from marvel_sumo.engine import GraphEngine
from marvel_sumo.engine.world import World
from marvel_sumo.errors import MarvelError
from marvel_sumo.evaluate import Scoreboard, episode_seeds
from marvel_sumo.marvel.checkpoint import build_model, load_checkpoint
from marvel_sumo.marvel.config import TrainConfig
from marvel_sumo.marvel.features import NODE_FEATURES
from marvel_sumo.marvel.policy import MarvelPolicy
from marvel_sumo.marvel.train import model_card, train
from marvel_sumo.policies.base import PolicySpec

SCOUT_SEEDS = (628, 603)  # train-split scout missions where the teacher detours and DOT does not
SMALL = dict(dim=16, hidden=32, layers=2, expert_samples=16, eval_episodes=0, seed=3)


def _team_sota(scenario, policy, episodes=300):
    board = Scoreboard(scenario)
    engine = GraphEngine()
    for seed in episode_seeds(11, episodes):
        board.add(engine.run_episode(scenario, policy, seed))
    return board.team_sota


@pytest.mark.slow
def test_short_training_raises_the_on_time_rate(tmp_path, b_first):
    config = TrainConfig(episodes=160, teams="scenario", **SMALL)
    torch.manual_seed(config.seed)
    untrained = build_model(model_card(config, [b_first], 16 + len(NODE_FEATURES), "", {}, 0, 0))
    before = _team_sota(b_first, MarvelPolicy.from_model(
        untrained.eval(), model_card(config, [b_first], 16 + len(NODE_FEATURES), "", {}, 0, 0)))
    card = train([b_first], config, tmp_path / "b.pt", progress=False)
    after = _team_sota(b_first, MarvelPolicy(checkpoint=str(tmp_path / "b.pt")))
    assert card["episodes_done"] == 160
    assert after > before + 0.03, (before, after)


def test_cli_train_resume_and_evaluate(tmp_path, capsys):
    out = tmp_path / "ill.pt"
    common = ["--dim", "16", "--hidden", "32", "--expert-samples", "8", "--eval-episodes", "0",
              "--no-progress"]
    scenario = "scenarios/illustrative_b_first.toml"
    assert main(["train", scenario, "-o", str(out), "--episodes", "8", *common]) == 0
    assert main(["train", scenario, "-o", str(out), "--episodes", "12", "--resume",
                 *common]) == 0
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["episodes_done"] == 12 and card["config"]["episodes"] == 12
    assert card["command"].startswith("marvel-sumo train") and "--resume" not in card["command"]
    assert card["resumed_with"] and "--resume" in card["resumed_with"][0]
    assert card["package_version"] and card["network"] == "illustrative"
    assert load_checkpoint(out)["training"]["episode"] == 12
    capsys.readouterr()
    assert main(["evaluate", scenario, "--policy", "marvel", "--checkpoint", str(out),
                 "--episodes", "20", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == "marvel" and summary["episodes"] == 20


def test_train_rejects_bad_options(tmp_path, capsys):
    assert main(["train", "scenarios/illustrative_b_first.toml", "-o", str(tmp_path / "x.pt"),
                 "--expert", "oracle", "--no-progress"]) == 2
    assert "expert must be" in capsys.readouterr().err
    with pytest.raises(MarvelError, match="needs scenario files"):
        TrainConfig(expert="team-dp", teams="random").check()


@pytest.mark.parametrize("scenario, detour", [("b_first", True), ("a_first", False)])
def test_shipped_illustrative_policy_reproduces_the_team_behaviour(request, scenario, detour):
    """The exact team policy's behaviour (team-dp): with B first, A detours through node 13
    while it reaches node 10 early (by t ≈ 1.04) and goes straight when late; with A first it
    goes straight."""
    s = request.getfixturevalue(scenario)
    net = s.network
    policy = PolicySpec("marvel").build()
    engine = GraphEngine()
    seeds = list(episode_seeds(0, 200))
    first = net.edge(net.index(9), net.index(10))
    early = np.array([World(s, seed).cost(0, first, 0) <= 1.04 for seed in seeds])
    through_13 = np.array([net.index(13) in engine.run_episode(s, policy, seed).robots[0].path
                           for seed in seeds])
    if detour:
        assert through_13[early].mean() >= 0.9 and through_13[~early].mean() <= 0.3
    else:
        assert through_13.mean() <= 0.1


def _detour_share(policy, jobs, episodes=40):
    engine = GraphEngine()
    hits = [tail in engine.run_episode(s, policy, seed).robots[1].path
            for s, tail in jobs for seed in episode_seeds(5, episodes)]
    return sum(hits) / len(hits)


@pytest.mark.slow
def test_short_training_on_scout_missions_raises_the_detour_share(tmp_path, networks_dir):
    """The mechanism the shipped policies rely on: trained on scout missions (with the
    DOT-rollout teacher's labels), the scout learns to pass the tail of the edge it can reveal."""
    from marvel_sumo.network import open_network
    from marvel_sumo.scenario import Scenario
    from marvel_sumo.scenario.missions import mission_and_situation
    from marvel_sumo.scenario.split import TRAIN

    base = Scenario(name="SiouxFalls", network=open_network(str(networks_dir / "SiouxFalls")),
                    robots=())
    missions, jobs = [], []
    for seed in SCOUT_SEEDS:
        scenario, situation = mission_and_situation(base, "scout", seed, split=TRAIN)
        missions.append(scenario)
        jobs.append((scenario, int(base.network.tail[situation.edge])))
    config = TrainConfig(episodes=150, teams="scenario", **{**SMALL, "expert_samples": 8})
    torch.manual_seed(config.seed)
    card = model_card(config, missions, 16 + len(NODE_FEATURES), "", {}, 0, 0)
    before = _detour_share(MarvelPolicy.from_model(build_model(card).eval(), card), jobs)
    train(missions, config, tmp_path / "scout.pt", progress=False)
    after = _detour_share(MarvelPolicy(checkpoint=str(tmp_path / "scout.pt")), jobs)
    print("detour share before", before, "after", after)
    assert after >= before + 0.15, (before, after)
