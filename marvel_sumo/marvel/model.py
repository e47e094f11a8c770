"""The MARVEL policy network (paper §IV-B, eq. 9–14).

Encoder: a linear projection of the node features, then ``layers`` graph-attention layers
(PyTorch Geometric ``GATConv``, 8 heads × 16 = 128 dimensions, edge features in the attention),
each with a residual connection and layer normalisation. The sum over u includes v itself: the
input carries each node's self-loop (edge features: the mean of its incoming links', what
``GATConv`` would add in each layer), added once per decision by the feature builder:

    e_vu = LeakyReLU(aᵀ[W h_v ‖ W h_u ‖ W_e x_vu])                      (eq. 9–10)
    α_vu = softmax_u(e_vu)                                             (eq. 11)
    h_v' = ‖_{k=1..8} ELU(Σ_u α^k_vu W^k h_u)                          (eq. 12–13)

Decoder, the compatibility layer (eq. 14): the current node i queries its allowed out-neighbours
j (the open out-edges the engine offers, so a closed or absent edge can never be chosen),

    θ_ij = (W_q [h_i ‖ h̄])ᵀ (W_k [h_j ‖ c_ij]) / √d + w_cᵀ c_ij,
    π(j | s) = softmax_j(C · tanh(θ_ij / C))

with h̄ = ELU(W_c x̄) a graph context from the mean node features x̄ of the whole network,
c_ij the choice features of `features.py` and C = 10 (the usual soft clipping of attention
decoders). The linear read-out w_cᵀ c_ij lets the slack features act from the first update.
Sampling from π in training, argmax in evaluation.

The ablation ``attention=False`` swaps the GAT layers for GCN layers (``GCNConv``).
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F
from torch_geometric.nn import GATConv, GCNConv

from marvel_sumo.marvel.features import CHOICE_FEATURES, EDGE_FEATURES, DecisionInput


class MarvelNet(nn.Module):
    """Scores the choices of one decision.

    Args:
        node_dim: node feature size (embedding dimension + the named features).
        hidden: model dimension d (128).
        heads: attention heads (8); ``hidden`` must be divisible by it.
        layers: message-passing layers.
        attention: GAT layers (True) or GCN layers (the ablation).
        clip: C of the tanh clipping of the compatibilities.
        choice_dim: number of choice features (the card's ``choice_features``).

    Shapes: ``forward(DecisionInput)`` → logits ``[C]`` over ``choice_heads``.
    """

    def __init__(self, node_dim: int, hidden: int = 128, heads: int = 8, layers: int = 2,
                 attention: bool = True, clip: float = 10.0,
                 choice_dim: int = len(CHOICE_FEATURES)) -> None:
        super().__init__()
        if hidden % heads:
            raise ValueError(f"hidden {hidden} is not divisible by heads {heads}")
        self.hidden = hidden
        self.clip = clip
        self.encode = nn.Linear(node_dim, hidden)
        # the self-loops are in the input (`DecisionInput`: added once, not once per layer)
        self.convs = nn.ModuleList(
            GATConv(hidden, hidden // heads, heads=heads, edge_dim=len(EDGE_FEATURES),
                    add_self_loops=False)
            if attention else GCNConv(hidden, hidden) for _ in range(layers))
        self.norms = nn.ModuleList(nn.LayerNorm(hidden) for _ in range(layers))
        self.attention = attention
        self.context = nn.Linear(node_dim, hidden)
        self.query = nn.Linear(2 * hidden, hidden)
        self.key = nn.Linear(hidden + choice_dim, hidden)
        self.prior = nn.Linear(choice_dim, 1)

    def forward(self, d: DecisionInput) -> torch.Tensor:
        h = F.elu(self.encode(d.x))
        for conv, norm in zip(self.convs, self.norms):
            message = conv(h, d.edge_index, d.edge_attr) if self.attention else \
                conv(h, d.edge_index)
            h = norm(h + F.elu(message))
        query = self.query(torch.cat([h[d.current], F.elu(self.context(d.context))]))
        keys = self.key(torch.cat([h[d.choice_heads], d.choice_attr], dim=1))
        theta = keys @ query / math.sqrt(self.hidden) + self.prior(d.choice_attr).squeeze(1)
        return self.clip * torch.tanh(theta / self.clip)
