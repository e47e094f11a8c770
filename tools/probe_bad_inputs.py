"""Try bad inputs and faults on the `marvel-sumo` command and classify what happens (issue 13).

Each case runs the command in a fresh empty working folder and is classified as

- ``clear``: exit status 2, one line on stderr, no traceback, nothing written;
- ``traceback``: a Python traceback on stderr;
- ``silent``: accepted (exit 0) or something written — the bad input went unnoticed;
- ``other``: anything else (e.g. exit 2 with several lines), printed in full.

Faults (class 5: signals and children) are ``survived`` (no process or staging folder left) or
``left behind``. Run from the repository root, with the real networks optional:

    python tools/probe_bad_inputs.py            # a table by class, then the count
    python tools/probe_bad_inputs.py --verbose  # every case with its stderr line
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "scenarios"
B_FIRST = str(SHIPPED / "illustrative_b_first.toml")
NET = SHIPPED / "illustrative"
POLICY = REPO / "policy" / "illustrative.pt"
CLI = [sys.executable, "-c", "import sys; from marvel_sumo.cli import main; sys.exit(main())"]
CLASSES = {1: "option ranges", 2: "output paths", 3: "silent data", 4: "checkpoints",
           5: "signals, children", 6: "convert re-run", 7: "what a user sees"}


# -- inputs -----------------------------------------------------------------------------------

def _network(folder: Path, name: str, edit) -> str:
    target = folder / name
    shutil.copytree(NET, target)
    edit(target)
    return str(target)


def _edit_lines(path: Path, edit) -> None:
    path.write_text("\n".join(edit(path.read_text().splitlines())) + "\n")


def _first_link_row(lines: list[str]) -> int:
    return next(i for i, line in enumerate(lines) if line.strip() and line.split()[0] == "1")


def _set_link(lines, column: int, value: str):
    row = _first_link_row(lines)
    fields = lines[row].split()
    fields[column] = value
    lines[row] = "\t" + "\t".join(fields)
    return lines


def _checkpoint(folder: Path, name: str, edit) -> str:
    import torch
    payload = torch.load(POLICY, map_location="cpu", weights_only=True)
    edit(payload)
    torch.save(payload, folder / name)
    return str(folder / name)


def _card(edit):
    def apply(payload):
        card = json.loads(payload["card"])
        edit(card)
        payload["card"] = json.dumps(card)
    return apply


def _scenario(folder: Path, name: str, old: str, new: str) -> str:
    text = Path(B_FIRST).read_text().replace('network = "illustrative"', f'network = "{NET}"')
    (folder / name).write_text(text.replace(old, new))
    return str(folder / name)


def build_inputs(folder: Path) -> dict[str, str]:
    """The bad files the cases name, written into ``folder``."""
    origin = lambda lines: lines + [l for l in lines if l.strip().startswith("Origin")][:1] + \
        [lines[[i for i, l in enumerate(lines) if l.strip().startswith("Origin")][0] + 1]]
    made = {
        "trips_repeated_origin": _network(folder, "rep_origin", lambda d: _edit_lines(
            d / "illustrative_trips.tntp", origin)),
        "self_loop": _network(folder, "self_loop", lambda d: _edit_lines(
            d / "illustrative_net.tntp", lambda ls: _set_link(ls, 1, ls[_first_link_row(ls)]
                                                              .split()[0]))),
        "huge_fft": _network(folder, "huge_fft", lambda d: _edit_lines(
            d / "illustrative_net.tntp", lambda ls: _set_link(ls, 4, "1e308"))),
        "two_nets": _network(folder, "two_nets", lambda d: shutil.copy(
            d / "illustrative_net.tntp", d / "other_net.tntp")),
        "nan_fft": _network(folder, "nan_fft", lambda d: _edit_lines(
            d / "illustrative_net.tntp", lambda ls: _set_link(ls, 4, "nan"))),
        "negative_capacity": _network(folder, "neg_cap", lambda d: _edit_lines(
            d / "illustrative_net.tntp", lambda ls: _set_link(ls, 2, "-5"))),
        "seed_negative": _scenario(folder, "seed.toml", "seed = 0", "seed = -1"),
        "seed_huge": _scenario(folder, "seed_huge.toml", "seed = 0", "seed = 99999999999999"),
        "weight_zero": _scenario(folder, "weight.toml", "weight = 0.3", "weight = 0.0"),
        "budget_nan": _scenario(folder, "budget.toml", "budget = 4.8", "budget = nan"),
        "noise_pt": str(folder / "noise.pt"),
        "empty_pt": str(folder / "empty.pt"),
        "nan_pt": _checkpoint(folder, "nan.pt", lambda p: p["state_dict"][next(iter(
            p["state_dict"]))].fill_(float("nan"))),
        "no_node_dim_pt": _checkpoint(folder, "no_node_dim.pt", _card(
            lambda c: c["model"].pop("node_dim"))),
        "heads0_pt": _checkpoint(folder, "heads0.pt", _card(
            lambda c: c["model"].__setitem__("heads", 0))),
        "list_state_pt": _checkpoint(folder, "list_state.pt", lambda p: p.__setitem__(
            "state_dict", [1, 2, 3])),
        "other_net_pt": _checkpoint(folder, "other_net.pt", _card(
            lambda c: c.__setitem__("network", "SiouxFalls"))),
        "file": str(folder / "a_file"),
    }
    Path(made["noise_pt"]).write_bytes(os.urandom(4096))
    Path(made["empty_pt"]).write_bytes(b"")
    Path(made["file"]).write_text("x")
    return made


def cases(i: dict[str, str]) -> list[tuple[int, str, list[str]]]:
    """(class, label, argv) of every bad input tried."""
    ev = ["evaluate", B_FIRST, "--episodes", "3", "--policy"]
    sets = [("reliable", "k=0"), ("reliable", "k=-1"), ("hop", "samples=0"), ("hop", "samples=-1"),
            ("dot", "delta=0"), ("dot", "delta=-1"), ("pi_tau", "tau=nan"), ("pi_tau", "tau=2"),
            ("ddp", "max_it=0"), ("ddp", "zeta=inf"), ("fma", "theta=-1"), ("pql", "alpha=0"),
            ("rao", "omega=0"), ("rollout", "samples=0"), ("expert", "surrogate=nosuch"),
            ("marvel", "sample=maybe"), ("marvel", "threads=0"), ("let", "nosuch=1")]
    one = [(1, f"--set {p} {s}", [*ev, p, "--set", s]) for p, s in sets]
    one += [(1, f"evaluate --episodes {n}", ["evaluate", B_FIRST, "--policy", "let",
                                              "--episodes", n]) for n in ("0", "-5", "x")]
    one += [(1, f"{c} --seed -1", [c, B_FIRST, *extra, "--seed", "-1"])
            for c, extra in (("evaluate", ["--policy", "let"]), ("compare", []),
                             ("simulate", []))]
    one += [(1, f"scenario {o} {v}", ["scenario", "illustrative", "-o", "s.toml", o, v])
            for o, v in (("--tf", "-1"), ("--tf", "nan"), ("--tf", "inf"), ("--fraction", "2"),
                         ("--fraction", "-0.1"), ("--robots", "0"), ("--seed", "-1"))]
    one += [(1, f"train {o} {v}", ["train", B_FIRST, "-o", "p.pt", o, v])
            for o, v in (("--checkpoint-every", "0"), ("--decay-every", "0"), ("--threads", "0"),
                         ("--heads", "3"), ("--lr", "nan"), ("--episodes", "0"), ("--seed", "-1"),
                         ("--batch", "0"), ("--holdout", "1"), ("--tf", "0,-1"))]
    one += [(1, f"simulate {o} {v}", ["simulate", B_FIRST, o, v])
            for o, v in (("--workers", "0"), ("--speed-dev", "-1"), ("--episodes", "0"))]
    one += [(1, f"calibrate {o} {v}", ["calibrate", "b", o, v])
            for o, v in (("--seeds", "0"), ("--min-samples", "0"), ("--workers", "0"))]
    one += [(1, "bench --episodes 0", ["bench", "--episodes", "0"]),
            (1, "demo --sumo-episodes 0", ["demo", "--sumo-episodes", "0"]),
            (1, "convert --demand-scale -1", ["convert", "illustrative", "-o", "b",
                                              "--demand-scale", "-1"]),
            (1, "TOML seed = -1", ["evaluate", i["seed_negative"], "--policy", "let"]),
            (1, "TOML seed = 1e14", ["evaluate", i["seed_huge"], "--policy", "let"]),
            (1, "TOML weight = 0", ["evaluate", i["weight_zero"], "--policy", "let"]),
            (1, "TOML budget = nan", ["evaluate", i["budget_nan"], "--policy", "let"])]
    two = [(2, f"scenario -o {label}", ["scenario", "illustrative", "-o", target])
           for label, target in (("in /proc", "/proc/x.toml"), ("under a file",
                                                                 i["file"] + "/x.toml"),
                                 ("on a folder", "/tmp"))]
    two += [(2, f"train -o {label}", ["train", B_FIRST, "-o", target, "--episodes", "1"])
            for label, target in (("in /proc", "/proc/p.pt"), ("under a file",
                                                               i["file"] + "/p.pt"))]
    two += [(2, "compare --plot x.xyz", ["compare", B_FIRST, "--plot", "x.xyz"]),
            (2, "compare --plot in /proc", ["compare", B_FIRST, "--plot", "/proc/x.png"]),
            (2, "compare --output under a file", ["compare", B_FIRST, "--output",
                                                  i["file"] + "/c.json"]),
            (2, "compare --policies rollout nosuch", ["compare", B_FIRST, "--policies",
                                                      "rollout", "nosuch"]),
            (2, "compare --policies oracle-with-typo", ["compare", B_FIRST, "--policies",
                                                        "let", "orcale"]),
            (2, "convert -o a file", ["convert", "illustrative", "-o", i["file"]]),
            (2, "simulate --keep a file", ["simulate", B_FIRST, "--keep", i["file"]]),
            (2, "calibrate -o in /proc", ["calibrate", "nowhere", "-o", "/proc/c.json"])]
    three = [(3, label, ["info", i[key]]) for label, key in (
        ("repeated Origin block", "trips_repeated_origin"), ("self-loop link", "self_loop"),
        ("free-flow time 1e308", "huge_fft"), ("two *_net.tntp in a folder", "two_nets"),
        ("free-flow time nan", "nan_fft"), ("negative capacity", "negative_capacity"))]
    three += [(3, "no such network", ["info", "NoSuchNetwork"]),
              (3, "fetch unknown name", ["networks", "fetch", "NoSuchNetwork", "--to", "n"]),
              (3, "fetch unreachable host", ["networks", "fetch", "SiouxFalls", "--to", "n",
                                             "--base-url", "http://127.0.0.1:9"])]
    mv = ["evaluate", B_FIRST, "--policy", "marvel", "--episodes", "2", "--checkpoint"]
    four = [(4, label, [*mv, i[key]]) for label, key in (
        ("random bytes", "noise_pt"), ("empty file", "empty_pt"), ("NaN weights", "nan_pt"),
        ("card without node_dim", "no_node_dim_pt"), ("card heads 0", "heads0_pt"),
        ("state_dict a list", "list_state_pt"), ("other network", "other_net_pt"))]
    four += [(4, "no such checkpoint", [*mv, "nosuch.pt"]),
             (4, "--resume onto another network", ["train", B_FIRST, "-o", i["other_net_pt"],
                                                   "--resume", "--episodes", "1"]),
             (4, "--resume with no checkpoint", ["train", B_FIRST, "-o", "p.pt", "--resume"])]
    return one + two + three + four


# -- running and classifying ------------------------------------------------------------------

def classify(rc: int, err: str, written: list[str]) -> str:
    lines = [line for line in err.splitlines() if line.strip() and "\r" not in line and
             "it/s" not in line and "ep/s" not in line]
    if "Traceback" in err:
        return "traceback"
    if rc == 0 or written:
        return "silent"
    if rc == 2 and len(lines) == 1:
        return "clear"
    return "other"


def run_case(argv: list[str], timeout: float) -> tuple[str, int, str]:
    with tempfile.TemporaryDirectory(prefix="marvel-probe-") as work:
        try:
            done = subprocess.run([*CLI, *argv], cwd=work, capture_output=True, text=True,
                                  timeout=timeout, stdin=subprocess.DEVNULL)
            rc, err = done.returncode, done.stderr
        except subprocess.TimeoutExpired:  # the bad value was accepted and the work ran
            return "silent", -1, f"still running after {timeout:g} s"
        written = [str(p) for p in Path(work).rglob("*")]
    return classify(rc, err, written), rc, err.strip().splitlines()[-1] if err.strip() else ""


def _descendants(pid: int) -> list[int]:
    import psutil
    try:
        return [p.pid for p in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _alive(pids: list[int]) -> list[int]:
    import psutil
    return [p for p in pids if psutil.pid_exists(p) and
            psutil.Process(p).status() != psutil.STATUS_ZOMBIE]


def fault(argv: list[str], want_children: int, how: int, work: Path) -> str:
    """Start ``argv``, wait for its children, send signal ``how``; report what is left."""
    child = subprocess.Popen([*CLI, *argv], cwd=work, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(_descendants(child.pid)) < want_children:
        time.sleep(0.2)
    time.sleep(1.0)
    kids = _descendants(child.pid)
    os.kill(child.pid, how)
    child.wait(120)
    time.sleep(3.0)
    return "survived" if not _alive(kids) else f"left behind ({len(_alive(kids))} processes)"


def faults(work: Path) -> list[tuple[int, str, str]]:
    """Class 5: signals to running commands, and the staging folders a killed run leaves."""
    results = []
    sim = ["simulate", B_FIRST, "--episodes", "200", "--workers", "2"]
    results.append((5, "SIGTERM simulate --workers 2", fault(sim, 3, signal.SIGTERM, work)))
    results.append((5, "SIGINT simulate --workers 2", fault(sim, 3, signal.SIGINT, work)))
    subprocess.run([*CLI, "convert", "SiouxFalls" if os.environ.get("MARVEL_NETWORKS") else
                    "illustrative", "-o", str(work / "bundle"), "--force"], cwd=work,
                   capture_output=True)
    cal = ["calibrate", str(work / "bundle"), "--seeds", "3"]
    results.append((5, "SIGTERM calibrate", fault(cal, 1, signal.SIGTERM, work)))
    results.append((5, "kill -9 calibrate (sumo child)", fault(cal, 1, signal.SIGKILL, work)))
    stale = [p for p in Path(tempfile.gettempdir()).iterdir()
             if p.name.startswith(".marvel-calibrate.staging-")]
    subprocess.run([*CLI, "calibrate", str(work / "bundle"), "--seeds", "1"], cwd=work,
                   capture_output=True)
    left = [p for p in stale if p.exists()]
    results.append((5, "kill -9 calibrate: staging folder removed by the next run",
                    "survived" if not left else f"left behind ({len(left)} folders)"))
    ev = ["evaluate", B_FIRST, "--policy", "rollout", "--episodes", "100000"]
    child = subprocess.Popen([*CLI, *ev], cwd=work, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=60)
    results.append((5, "SIGTERM evaluate", "survived" if child.returncode == 130 and
                    "Traceback" not in err else f"left behind (exit {child.returncode})"))
    return results


def convert_rerun(work: Path) -> list[tuple[int, str, str]]:
    """Class 6: convert into an existing bundle must not drop its calibration.json."""
    bundle = work / "rerun"
    subprocess.run([*CLI, "convert", "illustrative", "-o", str(bundle)], capture_output=True)
    (bundle / "calibration.json").write_text("{}")
    done = subprocess.run([*CLI, "convert", "illustrative", "-o", str(bundle)],
                          capture_output=True, text=True)
    kept = (bundle / "calibration.json").exists()
    outcome = "clear" if done.returncode == 2 and kept else \
        ("silent" if not kept else classify(done.returncode, done.stderr, []))
    return [(6, "convert into an existing bundle", outcome)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--verbose", action="store_true", help="print every case")
    parser.add_argument("--no-faults", action="store_true", help="skip the signal cases")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds a case may run before it counts as accepted (default 60)")
    args = parser.parse_args()
    results: list[tuple[int, str, str]] = []
    with tempfile.TemporaryDirectory(prefix="marvel-probe-inputs-") as folder:
        inputs = build_inputs(Path(folder))
        for number, label, argv in cases(inputs):
            outcome, rc, last = run_case(argv, args.timeout)
            results.append((number, label, outcome))
            if args.verbose or outcome != "clear":
                print(f"[{number}] {label:<42} {outcome:<10} exit {rc}: {last[:110]}",
                      flush=True)
        work = Path(folder) / "work"
        work.mkdir()
        results += convert_rerun(work)
        if not args.no_faults:
            results += faults(work)
    table: dict[int, Counter] = defaultdict(Counter)
    for number, label, outcome in results:
        table[number][outcome] += 1
        if number in (5, 6) and (args.verbose or outcome not in ("clear", "survived")):
            print(f"[{number}] {label:<42} {outcome}")
    kinds = ["clear", "traceback", "silent", "other", "survived", "left behind"]
    print(f"\n{'class':<24}{'tried':>6}" + "".join(f"{k:>13}" for k in kinds))
    total = Counter()
    for number in sorted(table):
        counts = Counter({k if not k.startswith("left") else "left behind": v
                          for k, v in table[number].items()})
        total += counts
        print(f"{number} {CLASSES[number]:<22}{sum(counts.values()):>6}" +
              "".join(f"{counts[k]:>13}" for k in kinds))
    print(f"{'all':<24}{sum(total.values()):>6}" + "".join(f"{total[k]:>13}" for k in kinds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
