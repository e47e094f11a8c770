"""The MARVEL network and policy: shapes, masking, determinism, checkpoints, shipped lookup."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from marvel_sumo.engine import GraphEngine
from marvel_sumo.errors import MarvelError
from marvel_sumo.marvel.checkpoint import FORMAT, load_model, save_checkpoint
from marvel_sumo.marvel.config import TrainConfig
from marvel_sumo.marvel.embedding import make_embedding
from marvel_sumo.marvel.features import (CHOICE_FEATURES, EDGE_FEATURES, NODE_FEATURES,
                                         FeatureBuilder)
from marvel_sumo.marvel.policy import MarvelPolicy, shipped_checkpoint
from marvel_sumo.marvel.train import model_card
from marvel_sumo.marvel.checkpoint import build_model


def _untrained(scenario, dim: int = 16, seed: int = 0):
    torch.manual_seed(seed)
    config = TrainConfig(dim=dim, hidden=32, heads=8)
    node_dim = dim + len(NODE_FEATURES)
    card = model_card(config, [scenario], node_dim, "test", {}, 0, 0.0)
    return build_model(card), card


class _Spy:
    """Runs a policy and records every (choices, chosen edge, knowledge state) it saw."""

    def __init__(self, policy):
        self.policy, self.name, self.seen = policy, "spy", []

    def reset(self, scenario, seed):
        self.policy.reset(scenario, seed)

    def decide(self, obs):
        edge = self.policy.decide(obs)
        self.seen.append((obs.choices.copy(), edge, obs.knowledge.state.copy(), obs.node))
        return edge


def _decision_inputs(policy, scenario, seed: int) -> list:
    """(choices, `DecisionInput`) of every decision of one episode that ``policy`` drives."""
    seen = []

    class Probe:
        name = "probe"

        def reset(self, scenario, seed):
            policy.reset(scenario, seed)

        def decide(self, obs):
            seen.append((obs.choices.copy(), policy._builder.build(obs)))
            return policy.decide(obs)

    GraphEngine().run_episode(scenario, Probe(), seed)
    return seen


def test_decision_input_and_logit_shapes(b_first):
    model, card = _untrained(b_first)
    net = b_first.network
    seen = _decision_inputs(MarvelPolicy.from_model(model, card), b_first, 3)
    for choices, d in seen:
        n, m = d.x.shape[0], d.edge_index.shape[1]
        assert n <= net.num_nodes and d.x.shape[1] == 16 + len(NODE_FEATURES)
        assert d.context.shape == (16 + len(NODE_FEATURES),)
        assert m <= 2 * net.num_edges + n and int(d.edge_index.max()) < n
        loops = d.edge_index[0] == d.edge_index[1]  # one per node, added for GATConv
        assert sorted(d.edge_index[0][loops].tolist()) == list(range(n))
        assert d.edge_attr.shape == (m, len(EDGE_FEATURES))
        assert d.choice_attr.shape == (len(choices), len(CHOICE_FEATURES))
        with torch.no_grad():
            logits = model(d)
        assert logits.shape == (len(choices),) and torch.isfinite(logits).all()
    assert max(len(choices) for choices, _ in seen) > 1


def test_self_loops_in_the_input_are_the_ones_gatconv_adds(b_first):
    """The builder adds each node's self-loop once (mean incoming edge features); each GAT
    layer then runs without its own, as checkpoints trained with GATConv's loops expect."""
    from torch_geometric.nn import GATConv

    model, card = _untrained(b_first)
    seen = _decision_inputs(MarvelPolicy.from_model(model, card), b_first, 3)
    conv = model.convs[0]
    own = GATConv(conv.in_channels, conv.out_channels, heads=conv.heads,
                  edge_dim=len(EDGE_FEATURES))  # adds and fills its loops itself
    own.load_state_dict(conv.state_dict())
    generator = torch.Generator().manual_seed(0)
    assert seen
    for _, d in seen:
        links = d.edge_index[0] != d.edge_index[1]
        h = torch.randn(d.x.shape[0], conv.in_channels, generator=generator)
        with torch.no_grad():
            expected = own(h, d.edge_index[:, links], d.edge_attr[links])
            got = conv(h, d.edge_index, d.edge_attr)
        assert torch.allclose(got, expected, atol=1e-5)


def test_never_picks_a_closed_or_absent_edge(b_first):
    model, card = _untrained(b_first)
    spy = _Spy(MarvelPolicy.from_model(model, card, sample=True))
    engine = GraphEngine()
    for seed in range(40):
        engine.run_episode(b_first, spy, seed)
    net = b_first.network
    closed_seen = False
    for choices, edge, state, node in spy.seen:
        assert edge in choices
        assert net.tail[edge] == node and state[edge] == 1  # an open out-edge of the node
        closed_seen |= bool((state[net.out_of(node)] == 2).any())
    assert closed_seen  # some decision had a closed out-edge on offer to avoid


def test_decisions_are_deterministic(b_first):
    engine = GraphEngine()
    runs = []
    for _ in range(2):
        model, card = _untrained(b_first, seed=5)
        policy = MarvelPolicy.from_model(model, card, sample=True)
        runs.append([engine.run_episode(b_first, policy, s).robots[0].path for s in range(10)])
    assert runs[0] == runs[1]


def test_embedding_does_not_depend_on_python_hash_seed(b_first):
    code = ("from marvel_sumo.scenario import load_scenario; "
            "from marvel_sumo.engine import Knowledge; "
            "from marvel_sumo.marvel.embedding import make_embedding; "
            f"s = load_scenario({str(b_first.source)!r}); "
            "v = make_embedding('adaptive', 16).vectors(s, Knowledge(s.p)); "
            "print(v.round(5).tobytes().hex()[:4000])")
    outputs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env={"PYTHONHASHSEED": seed, "PATH": "/usr/bin:/bin"},
                              check=True).stdout for seed in ("1", "2")}
    assert len(outputs) == 1
    here = make_embedding("adaptive", 16).vectors(b_first, _knowledge(b_first))
    assert here.round(5).tobytes().hex()[:4000] == outputs.pop().strip()


def _knowledge(scenario):
    from marvel_sumo.engine import Knowledge
    return Knowledge(scenario.p)


def test_embedding_is_cached_per_closed_set(b_first):
    embedding = make_embedding("adaptive", 16)
    knowledge = _knowledge(b_first)
    first = embedding.vectors(b_first, knowledge)
    knowledge.reveal(b_first.uncertain_edges, np.ones(b_first.network.num_edges, bool))
    assert embedding.vectors(b_first, knowledge) is first  # an open reveal changes nothing
    knowledge = _knowledge(b_first)
    knowledge.reveal(b_first.uncertain_edges, np.zeros(b_first.network.num_edges, bool))
    assert embedding.vectors(b_first, knowledge) is not first
    assert embedding.misses == 2


def test_incremental_embedding_refits_only_for_closures_on_its_chains(b_first):
    from marvel_sumo.engine import Knowledge
    net = b_first.network
    off = net.edge(net.index(13), net.index(14))  # on no least-μ path to 8 or 12
    on = net.edge(net.index(13), net.index(4))    # on B's
    p = b_first.p.copy()
    p[[off, on]] = 0.5
    embedding = make_embedding("incremental", 16)
    knowledge = Knowledge(p)
    first = embedding.vectors(b_first, knowledge)
    shut = np.ones(net.num_edges, bool)
    shut[off] = False
    knowledge.reveal(np.array([off]), shut)
    assert embedding.vectors(b_first, knowledge) is first and embedding.misses == 1
    # the refit it skipped would have given the same vectors
    assert np.array_equal(embedding._fit(b_first, knowledge.closed_key, (net.index(8),
                                                                         net.index(12))), first)
    shut[on] = False
    knowledge.reveal(np.array([on]), shut)
    assert not np.array_equal(embedding.vectors(b_first, knowledge), first)
    assert embedding.misses == 2


def test_checkpoint_round_trip(tmp_path, b_first):
    model, card = _untrained(b_first)
    path = tmp_path / "p.pt"
    save_checkpoint(path, model, card, {"episode": 3})
    loaded, loaded_card = load_model(path)
    assert loaded_card == card
    assert (tmp_path / "p.json").is_file() and not list(tmp_path.glob("*.partial"))
    for key, value in model.state_dict().items():
        assert torch.equal(value, loaded.state_dict()[key])
    engine = GraphEngine()
    a = MarvelPolicy.from_model(model.eval(), card)
    b = MarvelPolicy(checkpoint=str(path))
    for seed in range(5):
        assert engine.run_episode(b_first, a, seed).robots[1].path == \
            engine.run_episode(b_first, b, seed).robots[1].path


def test_card_settings_reach_the_features_and_embedding(b_first):
    """A card's ``dot_bins`` and ``embedding_starts`` are what the policy runs with; a card
    without them runs with 500 and 150, what it was trained with."""
    model, card = _untrained(b_first)
    policy = MarvelPolicy.from_model(model.eval(), card)
    policy.reset(b_first, 0)
    assert policy._builder._dot.max_bins == 500 and policy._embedding.starts == 150
    card["model"].update(dot_bins=37, embedding_starts=3)
    policy = MarvelPolicy.from_model(model.eval(), card)
    policy.reset(b_first, 0)
    assert policy._builder._dot.max_bins == 37 and policy._embedding.starts == 3
    assert policy._builder._dot.grid.bins(b_first.robots[0].budget) <= 37
    del card["model"]["dot_bins"], card["model"]["embedding_starts"]
    policy = MarvelPolicy.from_model(model.eval(), card)
    policy.reset(b_first, 0)
    assert policy._builder._dot.max_bins == 500 and policy._embedding.starts == 150


class _Payload:
    def __reduce__(self):
        return (print, ("this must never run",))


def test_refuses_a_checkpoint_with_pickled_code(tmp_path, capsys):
    path = tmp_path / "evil.pt"
    torch.save({"format": FORMAT, "state_dict": {}, "card": "{}", "training": _Payload()}, path)
    with pytest.raises(MarvelError, match="pickled code"):
        load_model(path)
    assert "must never run" not in capsys.readouterr().out


def test_shipped_policy_lookup(b_first):
    assert shipped_checkpoint(b_first).name == "illustrative.pt"
    renamed = b_first.with_robots(b_first.robots, name="nowhere")
    assert shipped_checkpoint(renamed).name == "illustrative.pt"  # by network name


def test_missing_shipped_policy_is_one_clear_error(b_first, monkeypatch, tmp_path):
    import marvel_sumo.marvel.policy as policy_module
    monkeypatch.setattr(policy_module, "SHIPPED", tmp_path)
    with pytest.raises(MarvelError, match="no shipped MARVEL policy"):
        MarvelPolicy().reset(b_first, 0)


def test_receptive_field_ball_gives_the_whole_graph_result(b_first):
    """L layers see L + 1 hops: the ball subgraph must reproduce the whole-graph logits."""
    model, card = _untrained(b_first)
    model.eval()
    embedding = make_embedding("adaptive", 16)
    ball = FeatureBuilder(b_first, embedding, hops=3)
    whole = FeatureBuilder(b_first, embedding, hops=b_first.network.num_nodes)
    checked = []

    class Compare:
        name = "compare"

        def reset(self, scenario, seed):
            pass

        def decide(self, obs):
            small, big = ball.build(obs), whole.build(obs)
            with torch.no_grad():
                assert torch.allclose(model(small), model(big), atol=1e-5)
            checked.append(small.x.shape[0] < big.x.shape[0])
            return int(obs.choices[0])

    for seed in range(3):
        GraphEngine().run_episode(b_first, Compare(), seed)
    assert any(checked)
