"""``marvel_sumo.env``: the team mission as a PettingZoo parallel environment over either engine.

    from marvel_sumo.env import parallel_env
    env = parallel_env("scenarios/illustrative_b_first.toml", engine="graph")
    observations, infos = env.reset(seed=0)        # episode 0 of `evaluate --seed 0`

See `marvel_sumo.env.parallel_env` for who acts, actions, rewards and seeds, and
`marvel_sumo.env.observations` for the observation layout. Needs the ``env`` extra
(``pip install -e ".[env]"``: pettingzoo, gymnasium, greenlet).
"""

from marvel_sumo.env.parallel_env import ENGINES, MarvelParallelEnv, parallel_env

__all__ = ["ENGINES", "MarvelParallelEnv", "parallel_env"]
