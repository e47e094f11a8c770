"""`marvel-sumo train SCENARIO|NETWORK [SCENARIO ...] -o policy/NAME.pt [--resume] [options]`.

A scenario file trains on its own team (``--teams scenario``, the default for scenario files;
several scenario files on one network are trained as one policy); a NETWORK trains on a fresh
random team each episode, from the training split of OD pairs. Every `TrainConfig` field is an
option (``--episodes``, ``--expert``, ``--no-attention``, ...), and the exact command goes into
the model card.
"""

from __future__ import annotations

import dataclasses
import shlex
from pathlib import Path

from marvel_sumo import validate
from marvel_sumo.cli.common import print_json
from marvel_sumo.errors import MarvelError
from marvel_sumo.marvel.config import TrainConfig

_ABLATIONS = {"no_attention": ("attention", False), "no_entropy": ("entropy_weight", 0.0),
              "no_ce": ("ce_weight", 0.0), "node2vec": ("embedding", "node2vec")}


def register(sub) -> None:
    parser = sub.add_parser("train", help="train a MARVEL policy (paper Algorithm 1)")
    parser.add_argument("inputs", nargs="+", metavar="SCENARIO|NETWORK",
                        help="scenario files (TOML) on one network, or one network")
    parser.add_argument("-o", "--output", type=Path, required=True,
                        help="checkpoint to write, e.g. policy/NAME.pt (card: NAME.json)")
    parser.add_argument("--resume", action="store_true",
                        help="continue from the checkpoint at --output")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print the model card as JSON")
    for name, (field, value) in _ABLATIONS.items():
        parser.add_argument(f"--{name.replace('_', '-')}", action="store_true",
                            help=f"ablation: {field} = {value}")
    for f in dataclasses.fields(TrainConfig):
        flag = f"--{f.name.replace('_', '-')}"
        if f.name == "tf":
            parser.add_argument(flag, type=lambda v: tuple(float(x) for x in v.split(",")),
                                default=None, help=f"comma-separated (default {f.default})")
        elif f.type in ("bool", bool):
            parser.add_argument(flag, type=lambda v: v.lower() in ("1", "true", "yes", "on"),
                                default=None, metavar="BOOL", help=f"(default {f.default})")
        else:
            kind = {"int": int, "float": float}.get(str(f.type), str)
            parser.add_argument(flag, type=kind, default=None, help=f"(default {f.default})")
    parser.set_defaults(func=run)


def _scenarios(inputs: list[str]):
    from marvel_sumo.network import open_network
    from marvel_sumo.scenario import Scenario, load_scenario
    from marvel_sumo.scenario.model import CostModel, UncertainSpec

    toml = [i for i in inputs if i.endswith(".toml")]
    if toml and len(toml) != len(inputs):
        raise MarvelError("give scenario files or one network, not both")
    if not toml:
        if len(inputs) != 1:
            raise MarvelError("give one network (or scenario files)")
        network = open_network(inputs[0])
        return [Scenario(name=network.name, network=network, robots=(), cost=CostModel(),
                         uncertain=UncertainSpec())], "random"
    loaded = [load_scenario(path) for path in toml]
    first = loaded[0]
    same = [first]
    for other in loaded[1:]:
        if (other.network.name, other.cost, other.uncertain, other.seed) != \
                (first.network.name, first.cost, first.uncertain, first.seed):
            raise MarvelError(f"{other.source}: trains with {first.source} only on the same "
                              "network, cost model, uncertain edges and seed")
        same.append(first.with_robots(other.robots, name=other.name))
    return same, "scenario"


def _command(args) -> str:
    """The command line that reproduces this run (inputs, output and every option given)."""
    words = ["marvel-sumo", "train", *args.inputs, "-o", str(args.output)]
    words += ["--resume"] * args.resume + ["--no-progress"] * args.no_progress
    words += [f"--{name.replace('_', '-')}" for name in _ABLATIONS if getattr(args, name)]
    for f in dataclasses.fields(TrainConfig):
        value = getattr(args, f.name)
        if value is not None:
            text = ",".join(map(str, value)) if isinstance(value, tuple) else str(value)
            words += [f"--{f.name.replace('_', '-')}", text]
    return " ".join(map(shlex.quote, words))


def run(args) -> int:
    from marvel_sumo.marvel.train import config_from, train
    from marvel_sumo.marvel.checkpoint import load_checkpoint

    validate.check_output(args.output, "--output")
    scenarios, teams = _scenarios(args.inputs)
    overrides = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainConfig)
                 if getattr(args, f.name) is not None}
    for name, (field, value) in _ABLATIONS.items():
        if getattr(args, name):
            overrides[field] = value
    overrides.setdefault("teams", teams)
    if args.resume:
        if not args.output.is_file():
            raise MarvelError(f"--resume: {args.output} does not exist")
        card = load_checkpoint(args.output)["card"]
        if card.get("network") != scenarios[0].network.name:
            raise MarvelError(f"--resume: {args.output} was trained on network "
                              f"{card.get('network')!r}, not {scenarios[0].network.name!r}")
        config = config_from(card, overrides)
    else:
        config = TrainConfig(**overrides)
    command = _command(args)
    card = train(scenarios, config, args.output, command=command, resume=args.resume,
                 progress=not args.no_progress)
    if args.json:
        print_json({"output": str(args.output), **card})
        return 0
    metrics = card["metrics"]
    on_time = metrics.get("train_on_time_last100")
    print(f"wrote {args.output} ({card['episodes_done']} episodes, "
          f"{card['train_wall_s']:.0f} s wall, {card.get('train_cpu_s', 0):.0f} s CPU"
          + (f", training on-time {on_time:.3f})" if on_time is not None else ")"))
    for name, entry in metrics.get("evaluation", {}).items():
        print(f"  {name}: team SOTA {entry['team_sota']:.4f} (LET {entry['let_team_sota']:.4f}, "
              f"{entry['episodes']} episodes)")
    return 0
