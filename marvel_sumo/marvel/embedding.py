"""Dynamic adaptive graph embedding (paper §III-B, §IV-A) and the canonical node2vec ablation.

The adaptive embedding is skip-gram (gensim Word2Vec, sg = 1, 128 dimensions) trained on a corpus
that describes how the team would move on the graph it currently knows:

- one *Dijkstra chain* per (node, team destination): the least-μ path from the node to that
  destination on the known graph (known-closed edges removed, unknown edges assumed open), as a
  sentence of node tokens — nodes that lie on the same routes to the team's goals end up close;
- *cost-weighted neighbour pairs*: every usable edge (u, v) as the sentence "u v", repeated more
  often the cheaper the edge (1 + round(2·median μ / μ_e), at most 4), so local structure is kept
  for nodes no chain visits.

The corpus depends only on the known-closed set and the team's destinations, so the vectors are
cached under (``Knowledge.closed_key``, destinations) and recomputed only when a reveal closes an
edge. Each fresh skip-gram run has its own arbitrary rotation, so its vectors are aligned to the
network's *reference* embedding (the same corpus with nothing closed and no destinations, i.e.
the neighbour pairs) by orthogonal Procrustes: the policy sees one coordinate frame per network.

The *incremental* variant (``"incremental"``, what new policies are trained with) makes an update
cheap enough for every decision on Winnipeg: the network's reference skip-gram model (neighbour
pairs, fitted once) is copied and trained one more pass on the Dijkstra chains of the current
state only, from at most ``starts`` start nodes per destination (a fixed, seeded sample of the
nodes). A warm start stays in the reference model's coordinate frame, so no Procrustes step is
needed. On a busy 2-core machine an update on Winnipeg costs tens of milliseconds instead of the
1.6 s of a fresh fit. Its corpus holds only the chains, so a closure that no chain runs along
changes nothing and costs no update (`IncrementalEmbedding._relevant`): on 8 Winnipeg episodes
of the shipped policy, 22 updates instead of 30, the same routes.

Determinism: ``workers=1``, a fixed ``seed`` and tokens that are the node indices as strings, with
``hashfxn`` = CRC-32 instead of Python's salted ``hash`` (gensim seeds each initial vector by
hashing the token), so results do not depend on PYTHONHASHSEED.
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from gensim.models import Word2Vec

from marvel_sumo.engine.knowledge import Knowledge
from marvel_sumo.errors import MarvelError
from marvel_sumo.network.road import RoadNetwork
from marvel_sumo.policies.lru import LRU
from marvel_sumo.scenario.model import Scenario

logging.getLogger("gensim").setLevel(logging.WARNING)

_MAX_REPEAT = 4
_CORPORA = 16  # Dijkstra-chain corpora kept by the incremental embedding


def stable_hash(token: str) -> int:
    """CRC-32 of the token: gensim's ``hashfxn`` without PYTHONHASHSEED dependence."""
    return zlib.crc32(token.encode())


@dataclass(frozen=True)
class SkipGram:
    """Word2Vec settings (skip-gram, paper §IV-A: 128 dimensions).

    A corpus gets ``epochs`` passes, fewer when it is large (``token_budget // tokens``, at least
    one), so an update costs about the same on Winnipeg as a few passes on a small network.
    """

    dim: int = 128
    window: int = 5
    negative: int = 5
    epochs: int = 5
    token_budget: int = 100_000
    seed: int = 0

    def epochs_for(self, tokens: int) -> int:
        return max(1, min(self.epochs, self.token_budget // max(tokens, 1)))

    def model(self, sentences: list[list[str]]) -> Word2Vec:
        """A skip-gram model trained on ``sentences``."""
        return Word2Vec(sentences=sentences, vector_size=self.dim, window=self.window,
                        min_count=1, sg=1, negative=self.negative, workers=1, seed=self.seed,
                        epochs=self.epochs_for(sum(map(len, sentences))), hashfxn=stable_hash)

    def fit(self, sentences: list[list[str]], num_nodes: int) -> np.ndarray:
        """Vectors ``[num_nodes, dim]``, unit length (zeros for nodes absent from the corpus)."""
        return self.vectors(self.model(sentences), num_nodes)

    def vectors(self, model: Word2Vec, num_nodes: int) -> np.ndarray:
        """A model's vectors as ``[num_nodes, dim]``, unit length (zeros for absent nodes)."""
        vectors = np.zeros((num_nodes, self.dim), dtype=np.float32)
        for token, row in model.wv.key_to_index.items():
            vectors[int(token)] = model.wv.vectors[row]
        norm = np.linalg.norm(vectors, axis=1, keepdims=True)
        return np.divide(vectors, norm, out=np.zeros_like(vectors), where=norm > 0)


def neighbour_pairs(scenario: Scenario, blocked: np.ndarray | None) -> list[list[str]]:
    """Every usable edge "u v", repeated 1 + round(2·median μ / μ_e) times (at most 4)."""
    net = scenario.network
    mu = scenario.mu
    scale = float(np.median(mu[mu > 0])) if (mu > 0).any() else 1.0
    repeat = np.minimum(_MAX_REPEAT, 1 + np.round(2 * scale / np.maximum(mu, 1e-9))).astype(int)
    pairs = []
    for e in range(net.num_edges):
        if blocked is None or not blocked[e]:
            pairs.extend([[str(net.tail[e]), str(net.head[e])]] * int(repeat[e]))
    return pairs


def dijkstra_chains(scenario: Scenario, destination: int, blocked: np.ndarray | None,
                    starts: np.ndarray | None = None) -> list[list[str]]:
    """The least-μ path from every node (or every node of ``starts``) that reaches
    ``destination`` (zones: their first step). The walk runs on Python lists (the
    predecessor array and the node tokens), not numpy scalars: on Winnipeg a call, Dijkstra
    included, takes about 6 ms instead of 15."""
    net = scenario.network
    mu, pred = scenario.reverse_graph.cost_to_go(scenario.mu, destination, blocked)
    successor = pred.tolist()
    reaches = np.isfinite(mu).tolist()
    is_zone = net.is_zone.tolist()
    tokens = _tokens(net.num_nodes)
    end = tokens[destination]
    chains = []
    for node in (range(net.num_nodes) if starts is None else starts.tolist()):
        start = node
        if node == destination:
            continue
        if is_zone[node]:  # a zone starts a path but no path passes through it
            edges = net.out_of(node)
            if blocked is not None:
                edges = edges[~blocked[edges]]
            if len(edges) == 0:
                continue
            total = scenario.mu[edges] + mu[net.head[edges]]
            if not np.isfinite(total.min()):
                continue
            start = int(net.head[edges[int(np.argmin(total))]])
            chain = [tokens[node]]
        elif not reaches[node]:
            continue
        else:
            chain = []
        while start != destination and start >= 0 and len(chain) <= net.num_nodes:
            chain.append(tokens[start])
            start = successor[start]
        chain.append(end)
        chains.append(chain)
    return chains


@lru_cache(maxsize=8)
def _tokens(num_nodes: int) -> tuple[str, ...]:
    """The node tokens "0", "1", ... of a network of ``num_nodes`` nodes."""
    return tuple(str(v) for v in range(num_nodes))


def procrustes(vectors: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``vectors`` rotated by the orthogonal R minimising ‖vectors·R − reference‖_F."""
    u, _, vt = np.linalg.svd(vectors.T @ reference)
    return (vectors @ (u @ vt)).astype(np.float32)


@dataclass
class AdaptiveEmbedding:
    """Node vectors for the known graph and the team's destinations (paper §III-B), cached."""

    skipgram: SkipGram = field(default_factory=SkipGram)
    capacity: int = 256
    _network: RoadNetwork | None = field(default=None, init=False, repr=False)
    _reference: np.ndarray | None = field(default=None, init=False, repr=False)
    _cache: LRU | None = field(default=None, init=False, repr=False)

    @property
    def misses(self) -> int:
        return self._cache.misses if self._cache is not None else 0

    @property
    def dim(self) -> int:
        return self.skipgram.dim

    def vectors(self, scenario: Scenario, knowledge: Knowledge) -> np.ndarray:
        """``[N, dim]`` for the current knowledge and the team's destinations."""
        if self._network is not scenario.network:
            self._network = scenario.network
            self._cache = LRU(self.capacity)
            self._start(scenario)
        destinations = tuple(sorted({r.destination for r in scenario.robots}))
        closed = self._relevant(scenario, knowledge.closed_key, destinations)
        return self._cache.get((closed, destinations),
                               lambda: self._fit(scenario, closed, destinations))

    def _relevant(self, scenario: Scenario, closed: tuple[int, ...],
                  destinations: tuple[int, ...]) -> tuple[int, ...]:
        """The closed edges the corpus depends on (here all: the neighbour pairs hold every
        usable edge)."""
        return closed

    def _start(self, scenario: Scenario) -> None:
        """Once per network: the reference embedding every later fit is aligned to."""
        self._reference = self.skipgram.fit(neighbour_pairs(scenario, None),
                                            scenario.network.num_nodes)

    def _fit(self, scenario: Scenario, closed: tuple[int, ...], destinations: tuple[int, ...]
             ) -> np.ndarray:
        blocked = _blocked(scenario, closed)
        corpus = neighbour_pairs(scenario, blocked)
        for destination in destinations:
            corpus.extend(dijkstra_chains(scenario, destination, blocked))
        return procrustes(self.skipgram.fit(corpus, scenario.network.num_nodes), self._reference)


@dataclass
class Node2VecEmbedding:
    """The canonical node2vec embedding (Grover & Leskovec 2016), static: the ablation.

    Second-order biased random walks (return parameter ``p``, in-out parameter ``q``;
    p = q = 1 is DeepWalk), ``walks`` per node of ``length`` steps, then skip-gram. It ignores the
    team and the knowledge, which is what the ablation measures.
    """

    skipgram: SkipGram = field(default_factory=SkipGram)
    walks: int = 10
    length: int = 20
    p: float = 1.0
    q: float = 1.0
    _network: RoadNetwork | None = field(default=None, init=False, repr=False)
    _vectors: np.ndarray | None = field(default=None, init=False, repr=False)
    misses: int = field(default=0, init=False)

    @property
    def dim(self) -> int:
        return self.skipgram.dim

    def vectors(self, scenario: Scenario, knowledge: Knowledge) -> np.ndarray:
        if self._network is not scenario.network:
            self._network = scenario.network
            self.misses += 1
            self._vectors = self.skipgram.fit(self._walks(scenario.network),
                                              scenario.network.num_nodes)
        return self._vectors

    def _walks(self, net: RoadNetwork) -> list[list[str]]:
        if self.p <= 0 or self.q <= 0:
            raise MarvelError(f"node2vec p and q must be positive, got p={self.p}, q={self.q}")
        rng = np.random.default_rng([self.skipgram.seed, 2016])
        successors = [net.head[net.out_of(u)] for u in range(net.num_nodes)]
        neighbour_sets = [set(s.tolist()) for s in successors]
        walks = []
        for _ in range(self.walks):
            for start in rng.permutation(net.num_nodes):
                walk = [int(start)]
                while len(walk) < self.length:
                    options = successors[walk[-1]]
                    if len(options) == 0:
                        break
                    if len(walk) == 1:
                        walk.append(int(rng.choice(options)))
                        continue
                    previous = walk[-2]
                    bias = np.array([1 / self.p if x == previous else
                                     1.0 if x in neighbour_sets[previous] else 1 / self.q
                                     for x in options])
                    walk.append(int(rng.choice(options, p=bias / bias.sum())))
                walks.append([str(v) for v in walk])
        return walks


@dataclass
class IncrementalEmbedding(AdaptiveEmbedding):
    """The adaptive embedding updated by warm starts (module docstring), cached like
    `AdaptiveEmbedding`.

    Args:
        starts: start nodes of the Dijkstra chains per destination (a fixed seeded sample
            when the network has more nodes).
    """

    starts: int = 150
    _model: Word2Vec | None = field(default=None, init=False, repr=False)
    _relevant_cache: LRU | None = field(default=None, init=False, repr=False)
    _chains: LRU | None = field(default=None, init=False, repr=False)

    def _start(self, scenario: Scenario) -> None:
        """Once per network: the reference skip-gram model every update starts from."""
        self._model = self.skipgram.model(neighbour_pairs(scenario, None))
        self._relevant_cache = LRU(16 * self.capacity)
        self._chains = LRU(_CORPORA)

    def _relevant(self, scenario: Scenario, closed: tuple[int, ...],
                  destinations: tuple[int, ...]) -> tuple[int, ...]:
        """The closed edges some Dijkstra chain would use: closing an edge that no chain of the
        corpus runs along leaves every chain — so the corpus and the update — as they were
        (closures only lengthen the paths that used them; up to how Dijkstra breaks a tie
        between equally short paths, never seen to differ), so the vectors are looked up
        under this smaller key and a closure off the team's chains costs no refit. Found like
        DOT's effective closures: from no closure, add the closed edges the chains use until
        none is left."""
        if not closed:
            return closed
        return self._relevant_cache.get((closed, destinations),
                                        lambda: self._grow(scenario, closed, destinations))

    def _grow(self, scenario: Scenario, closed: tuple[int, ...],
              destinations: tuple[int, ...]) -> tuple[int, ...]:
        net = scenario.network
        effective: tuple[int, ...] = ()
        while True:
            chains = self._corpus(scenario, effective, destinations)
            used = {(a, b) for chain in chains for a, b in zip(chain, chain[1:])}
            more = [e for e in closed if e not in effective
                    and (str(net.tail[e]), str(net.head[e])) in used]
            if not more:
                return effective
            effective = tuple(sorted((*effective, *more)))

    def _corpus(self, scenario: Scenario, closed: tuple[int, ...],
                destinations: tuple[int, ...]) -> list[list[str]]:
        """The Dijkstra chains of a state (the last few kept: `_grow` revisits its smaller
        closure sets on every new closure)."""
        return self._chains.get((closed, destinations),
                                lambda: self._chains_of(scenario, closed, destinations))

    def _chains_of(self, scenario: Scenario, closed: tuple[int, ...],
                   destinations: tuple[int, ...]) -> list[list[str]]:
        blocked = _blocked(scenario, closed)
        n = scenario.network.num_nodes
        corpus = []
        for destination in destinations:
            corpus.extend(dijkstra_chains(scenario, destination, blocked,
                                          self._starts(n, destination)))
        return corpus

    def _starts(self, num_nodes: int, destination: int) -> np.ndarray | None:
        if num_nodes <= self.starts:
            return None
        rng = np.random.default_rng([self.skipgram.seed, destination, 0xE3B])
        return np.sort(rng.choice(num_nodes, self.starts, replace=False))

    def _fit(self, scenario: Scenario, closed: tuple[int, ...], destinations: tuple[int, ...]
             ) -> np.ndarray:
        n = scenario.network.num_nodes
        corpus = self._corpus(scenario, closed, destinations)
        model = self._model
        # Train the reference model in place and put it back afterwards: cheaper than a copy.
        saved = (model.wv.vectors.copy(), model.syn1neg.copy(), model.random.get_state())
        try:
            if corpus:
                # each update is one pass from the reference at its initial rate, by design:
                # gensim's "alpha higher than previous training cycles" warning does not apply
                model.min_alpha_yet_reached = model.alpha
                model.train(corpus, total_examples=len(corpus), epochs=1)
            return self.skipgram.vectors(model, n)
        finally:
            model.wv.vectors[...], model.syn1neg[...] = saved[0], saved[1]
            model.random.set_state(saved[2])


def _blocked(scenario: Scenario, closed: tuple[int, ...]) -> np.ndarray | None:
    """The edge mask of ``closed`` (None when nothing is closed)."""
    if not closed:
        return None
    blocked = np.zeros(scenario.network.num_edges, dtype=bool)
    blocked[list(closed)] = True
    return blocked


def make_embedding(kind: str, dim: int = 128, seed: int = 0,
                   starts: int = IncrementalEmbedding.starts):
    """``"incremental"`` or ``"adaptive"`` (the method; warm-started or refitted updates) or
    ``"node2vec"`` (the ablation); ``starts``: the incremental updates' chain starts per
    destination."""
    skipgram = SkipGram(dim=dim, seed=seed)
    if kind == "incremental":
        return IncrementalEmbedding(skipgram=skipgram, starts=starts)
    if kind == "adaptive":
        return AdaptiveEmbedding(skipgram=skipgram)
    if kind == "node2vec":
        return Node2VecEmbedding(skipgram=skipgram)
    raise MarvelError(f"embedding must be 'incremental', 'adaptive' or 'node2vec', got {kind!r}")
