"""Imports every built-in policy module so that each registers its name."""

from marvel_sumo.policies import let, pi_tau, reliable  # noqa: F401
from marvel_sumo.policies import ddp, dot, fma, hop, pql, rao  # noqa: F401
from marvel_sumo.policies import expert, team_dp  # noqa: F401
from marvel_sumo.policies.base import register_lazy
register_lazy("rollout", "team rollout expert: Monte Carlo rollouts over the shared knowledge",
              "marvel_sumo.marvel.rollout:TeamRollout")
register_lazy("dot-rollout", "DOT for the robot's own route, overruled by team rollouts where a "
              "teammate gains (MARVEL's teacher)", "marvel_sumo.marvel.teacher:DotRollout")
register_lazy("marvel", "MARVEL: trained graph-attention policy (shipped or --checkpoint)",
              "marvel_sumo.marvel.policy:MarvelPolicy")
