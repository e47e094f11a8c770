"""The paper-scale comparison as a list of cells: networks × cases × policies (+ optional parts).

`SuiteConfig` is the whole configuration (its fields document themselves); `suite_cells` turns
it into cells. The default sizes are per network (`SIZES`): on SiouxFalls they aim at a 95 %
half-width ≤ 0.01 for the paired difference MARVEL − best baseline per tf (80 teams × 50
episodes, from the variance measured on 8 SiouxFalls teams); on the larger networks they are
what fits the whole default suite into about 90 minutes on a 2-core machine with 2 workers,
from cell timings measured there (a probe run of one case per network and kind). The report
prints the half-width each run achieved.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

from marvel_sumo.bench.cases import (ILLUSTRATIVE, MIRROR, SCOUT, TEAM, TF_VALUES, Case,
                                     illustrative_cases, scout_cases, team_cases)
from marvel_sumo.bench.cells import GRAPH, SUMO, Cell, file_digest
from marvel_sumo.errors import MarvelError
from marvel_sumo.policies.base import CLAIRVOYANT, PolicySpec

PAPER_NETWORKS = ("SiouxFalls", "Berlin-Friedrichshain", "Anaheim", "Winnipeg")
#: The paper's baselines and ours: the methods MARVEL is compared with ("best baseline").
BASELINES = ("let", "pi_tau", "reliable", "dot", "dot-path", "fma", "pql", "rao", "ddp", "hop")
#: MARVEL's teachers: reported, but not counted as baselines.
EXPERTS = ("expert", "rollout", "dot-rollout")
MARVEL = "marvel"
#: The exact Bayes-optimal team policy (`marvel_sumo.policies.team_dp`): the illustrative
#: scenarios only (the joint program is out of reach on the real networks).
EXACT = "team-dp"
ALL_POLICIES = (*BASELINES, *EXPERTS, MARVEL, EXACT, CLAIRVOYANT)
LEARNED = ("marvel",)

DEFAULT_EPISODES = 50   # episodes per cell
DEFAULT_SCREEN = 25     # episodes per cell of a screened policy


@dataclass(frozen=True)
class NetworkSize:
    """How many missions of each kind a network gets by default."""

    cases: int    # 2-robot team cases per tf
    scouts: int   # scout missions
    mirrors: int  # mirror missions (scouting does not pay)


#: Default sizes per network. A Winnipeg team case costs ~55 s of one core for all methods
#: (MARVEL's embedding fit, PQL's tables, HOP's scenarios), a SiouxFalls one ~5 s.
SIZES = {"SiouxFalls": NetworkSize(80, 12, 6), "Anaheim": NetworkSize(40, 12, 6),
         "Berlin-Friedrichshain": NetworkSize(20, 12, 6), "Winnipeg": NetworkSize(12, 4, 2)}
OTHER_SIZE = NetworkSize(20, 6, 3)
#: Policies run on the first `DEFAULT_SCREEN` episodes only (a share `DEFAULT_SCREEN` /
#: `DEFAULT_EPISODES` of the illustrative ones): on SiouxFalls they trail the leaders or
#: (rollout, a teacher) cost the most. Their paired differences use the common
#: episodes (episode seeds are a prefix: episode k is the same in a 50- and a 200-episode cell).
SCREENED = ("pi_tau", "fma", "dot-path", "pql", "rao", "ddp", "rollout", "dot-rollout")
#: Options the suite runs a policy with. `rollout` runs as the larger networks' training
#: teacher (8 sampled worlds, one scout continuation) rather than its 32-world default, which
#: costs ~20 s per Winnipeg scout-mission episode.
POLICY_OPTIONS = {"rollout": {"samples": 8, "scouts": 1},
                  "dot-rollout": {"samples": 16, "scouts": 1}}
#: `rollout` (a teacher, not a baseline) runs only on these networks (and the illustrative
#: scenarios): on Berlin-Friedrichshain's teams it wanders to the step limit (~50 s per
#: episode), on its and Winnipeg's scout missions one cell takes 5–15 minutes.
ROLLOUT_NETWORKS = ("SiouxFalls", "Anaheim")
#: ... and on these only on the scout and mirror missions (where the teacher is compared): on
#: Anaheim's 2-robot teams it cost ~40 cell-minutes of the old default run.
MISSIONS_ONLY = ("Anaheim",)
#: `dot-rollout` (the shipped policies' teacher, with SiouxFalls' training options) runs only on
#: these networks (and the illustrative scenarios): its rollouts drive DOT, whose p-aware tables
#: are re-solved per sampled world — cheap on SiouxFalls, up to seconds per Winnipeg decision.
TEACHER_NETWORKS = ("SiouxFalls",)
ABLATIONS = Path(__file__).resolve().parents[2] / "policy" / "ablations"


@dataclass
class SuiteConfig:
    """What the suite runs.

    Args:
        networks: the TNTP networks (paper: SiouxFalls, Berlin-Friedrichshain, Anaheim, Winnipeg).
        cases: 2-robot team cases per network and tf (None: the network's `SIZES` entry; so
            for ``scouts`` and ``mirrors``).
        episodes: episodes per cell (every policy of a case on the same episode seeds).
        screened: policies that run only the first ``screen_episodes`` episodes of a case.
        screen_episodes: their episodes per cell.
        scouts: scout missions per network (none where the generator is missing).
        mirrors: mirror missions per network (a robot should not detour).
        policies: the methods.
        rollout_networks: the networks `rollout` runs on (besides the illustrative scenarios).
        teacher_networks: the networks `dot-rollout` runs on (besides the illustrative ones).
        missions_only: networks where `rollout` and `dot-rollout` run on the scout and mirror
            missions only, not on the team cases.
        tfs: robot A's budget factors.
        seed: the suite seed the teams and missions are drawn from.
        illustrative_episodes: episodes per illustrative cell (0: leave them out).
        ablations: a folder of ``<Network>_<variant>.pt`` checkpoints run on that network's
            first ``ablation_cases`` tf = 1.0 team cases and on its scout missions (where a
            departure from DOT pays; absent folder: the report says "not run").
        sumo: also run ``sumo_policies`` in SUMO on the first ``sumo_cases`` tf = 1.0 team
            cases and the first ``sumo_scouts`` scout missions of ``sumo_networks`` (slow; off
            by default). The scout missions are where the methods' routes differ (on the first
            team cases every method took the same routes). A SUMO episode in which a policy
            would decide exactly as another one did on the same seed is not simulated again
            (the run folder's ``replays/``, :mod:`marvel_sumo.engine.replay`).
        sumo_bundle: the bundle folder the SUMO cells run in (e.g. one converted with
            ``--match-times equilibrium``, whose link times are the cost model's); None: the
            network's shipped or cached bundle at ``sumo_demand_scale``.
    """

    networks: tuple[str, ...] = PAPER_NETWORKS
    cases: int | None = None
    episodes: int = DEFAULT_EPISODES
    screened: tuple[str, ...] = SCREENED
    screen_episodes: int = DEFAULT_SCREEN
    scouts: int | None = None
    mirrors: int | None = None
    policies: tuple[str, ...] = ALL_POLICIES
    rollout_networks: tuple[str, ...] = ROLLOUT_NETWORKS
    teacher_networks: tuple[str, ...] = TEACHER_NETWORKS
    missions_only: tuple[str, ...] = MISSIONS_ONLY
    tfs: tuple[float, ...] = TF_VALUES
    seed: int = 0
    illustrative_episodes: int = 4000
    ablations: str = str(ABLATIONS)
    ablation_cases: int = 40
    sumo: bool = False
    sumo_networks: tuple[str, ...] = ("SiouxFalls",)
    sumo_cases: int = 2
    sumo_scouts: int = 4
    sumo_episodes: int = 20
    sumo_policies: tuple[str, ...] = ("let", "reliable", "hop", "dot", "marvel")
    sumo_demand_scale: float | None = None
    sumo_bundle: str | None = None

    @classmethod
    def quick(cls, **changes) -> "SuiteConfig":
        """A few minutes: SiouxFalls, one case per tf, 20 episodes, every policy."""
        return replace(cls(networks=("SiouxFalls",), cases=1, episodes=20, screen_episodes=10,
                           scouts=1, mirrors=1,
                           illustrative_episodes=200, sumo_cases=1, sumo_scouts=1,
                           sumo_episodes=2), **changes)

    def size(self, network: str) -> NetworkSize:
        """The network's numbers of team cases per tf, scout and mirror missions."""
        default = SIZES.get(network, OTHER_SIZE)
        pick = lambda given, fallback: fallback if given is None else given  # noqa: E731
        return NetworkSize(pick(self.cases, default.cases), pick(self.scouts, default.scouts),
                           pick(self.mirrors, default.mirrors))

    def episodes_of(self, policy: str, episodes: int | None = None) -> int:
        """Episodes of ``policy``'s cells in cases of ``episodes`` (default: the team cases)."""
        episodes = self.episodes if episodes is None else episodes
        if policy in self.screened and self.screen_episodes < self.episodes:
            return max(1, episodes * self.screen_episodes // self.episodes)
        return episodes

    def as_dict(self) -> dict:
        return asdict(self)


def suite_cells(config: SuiteConfig) -> list[Cell]:
    """Every cell of the suite, in a stable order."""
    cells: list[Cell] = []
    for network in config.networks:
        size = config.size(network)
        cases = team_cases(network, size.cases, config.seed, config.tfs)
        cases += scout_cases(network, size.scouts, config.seed)
        cases += scout_cases(network, size.mirrors, config.seed, MIRROR)
        cells += [_cell(case, name, config.episodes_of(name)) for case in cases
                  for name in config.policies if _runs(config, name, case)]
        cells += _ablation_cells(config, network, cases)
    if config.illustrative_episodes > 0:
        cells += [_cell(case, name, config.episodes_of(name, config.illustrative_episodes))
                  for case in illustrative_cases() for name in config.policies
                  if _runs(config, name, case)]
    if config.sumo:
        cells += _sumo_cells(config)
    return cells


def _runs(config: SuiteConfig, name: str, case: Case) -> bool:
    """Whether policy ``name`` runs on ``case`` (`rollout` only on `rollout_networks`,
    `dot-rollout` only on `teacher_networks`, either only on missions on `missions_only`,
    `team-dp` only on the illustrative scenarios)."""
    if case.kind == ILLUSTRATIVE:
        return True
    if name == EXACT:
        return False
    only = {"rollout": config.rollout_networks, "dot-rollout": config.teacher_networks}
    if name not in only:
        return True
    return case.network in only[name] and not (case.kind == TEAM and
                                               case.network in config.missions_only)


def _cell(case: Case, name: str, episodes: int, engine: str = GRAPH, engine_options=(),
          label: str | None = None, checkpoint: Path | None = None) -> Cell:
    label = label or name
    if name not in LEARNED:
        spec = PolicySpec(name, dict(POLICY_OPTIONS.get(name, {})))
        return Cell(case, label, spec, episodes, engine, engine_options)
    if checkpoint is None:
        try:
            checkpoint = _shipped(case)
        except MarvelError as exc:
            return Cell(case, label, PolicySpec(name), episodes, engine, engine_options,
                        unavailable=str(exc))
    return Cell(case, label, PolicySpec(name, {"checkpoint": str(checkpoint)}), episodes,
                engine, engine_options, policy_file=file_digest(checkpoint))


def _shipped(case: Case) -> Path:
    from marvel_sumo.marvel.policy import shipped_checkpoint
    return shipped_checkpoint(case.build())


def ablation_checkpoints(folder: str | Path, network: str) -> dict[str, Path]:
    """Variant name -> checkpoint, from ``folder/<network>_<variant>.pt``."""
    folder = Path(folder)
    if not folder.is_dir():
        return {}
    prefix = f"{network}_"
    return {p.stem[len(prefix):]: p for p in sorted(folder.glob(f"{prefix}*.pt"))}


def _ablation_cells(config: SuiteConfig, network: str, cases: list[Case]) -> list[Cell]:
    variants = ablation_checkpoints(config.ablations, network)
    chosen = [c for c in cases if (c.kind == TEAM and c.tf == 1.0
                                   and c.index < config.ablation_cases) or c.kind == SCOUT]
    return [_cell(case, MARVEL, config.episodes, label=f"{MARVEL}:{variant}", checkpoint=path)
            for variant, path in variants.items() for case in chosen]


def _sumo_cells(config: SuiteConfig) -> list[Cell]:
    """SUMO cells, and their graph-engine counterparts where the main comparison lacks them
    (the report pairs a SUMO cell with the first episodes of the graph cell of its case)."""
    options = ((("bundle", str(Path(config.sumo_bundle).resolve())),) if config.sumo_bundle
               else (("demand_scale", config.sumo_demand_scale),))
    cells = []
    for network in config.sumo_networks:
        size = config.size(network)
        chosen = [(case, case.index < size.cases and 1.0 in config.tfs)
                  for case in team_cases(network, config.sumo_cases, config.seed, (1.0,))]
        chosen += [(case, case.index < size.scouts)
                   for case in scout_cases(network, config.sumo_scouts, config.seed)]
        for case, in_main in chosen:
            covered = network in config.networks and in_main
            for name in config.sumo_policies:
                sumo = _cell(case, name, config.sumo_episodes, SUMO, options)
                cells.append(sumo)
                if not (covered and name in config.policies
                        and config.episodes_of(name) >= config.sumo_episodes):
                    cells.append(_cell(case, name, config.sumo_episodes))
    return cells


def prepare_sumo(cells: list[Cell]) -> None:
    """Convert each SUMO cell's network once, here, before workers start (they share the cache)."""
    from marvel_sumo.engine.sumo import SumoEngine
    seen = set()
    for cell in cells:
        if cell.engine == SUMO and (cell.case.network, cell.engine_options) not in seen:
            seen.add((cell.case.network, cell.engine_options))
            SumoEngine(**dict(cell.engine_options)).resolve_bundle(cell.case.build())
