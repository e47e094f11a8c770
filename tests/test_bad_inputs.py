"""Bad inputs get one clear line and exit status 2, and nothing is written (issue 13).

One or more cases per class of the issue: option ranges, output paths, silent data problems,
checkpoints, signals and children, re-running convert, what a user sees, and what a policy is
shown. Commands run in-process (``marvel_sumo.cli.main``) with the working folder set to an empty
``out`` folder, which must still be empty afterwards.
"""

from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from marvel_sumo.cli import main
from marvel_sumo.network.locate import SHIPPED

B_FIRST = str(SHIPPED / "illustrative_b_first.toml")
ILLUSTRATIVE = SHIPPED / "illustrative"
POLICY = Path(__file__).resolve().parents[1] / "policy" / "illustrative.pt"
_PROGRESS = re.compile(r"\d+/\d+ \[[\d:<?]+, [^]]*/s\]")
CLI = [sys.executable, "-c", "import sys; from marvel_sumo.cli import main; sys.exit(main())"]


@pytest.fixture
def out(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "out"
    folder.mkdir()
    monkeypatch.chdir(folder)
    previous = signal.getsignal(signal.SIGTERM)
    yield folder
    signal.signal(signal.SIGTERM, previous)  # main() installs its own SIGTERM handler


@pytest.fixture
def inputs(tmp_path) -> Path:
    folder = tmp_path / "in"
    folder.mkdir()
    return folder


def refused(capsys, argv: list[str], *names: str) -> str:
    """Run ``argv``: exit 2, one line on stderr naming every one of ``names``; returns it."""
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    # What a terminal shows: a progress bar (cleared with "\r" on a terminal) is not a line.
    err = "\n".join(line.rsplit("\r", 1)[-1].strip()
                    for line in capsys.readouterr().err.splitlines()
                    if line.strip() and not _PROGRESS.search(line)).strip()
    assert status == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for name in names:
        assert name in err, err
    return err


def nothing_in(folder: Path) -> None:
    assert not list(folder.rglob("*")), list(folder.rglob("*"))


# -- 1. option values are range-checked -------------------------------------------------------

@pytest.mark.parametrize("argv, name", [
    (["evaluate", B_FIRST, "--policy", "let", "--episodes", "0"], "--episodes"),
    (["evaluate", B_FIRST, "--policy", "let", "--episodes", "-5"], "--episodes"),
    (["evaluate", B_FIRST, "--policy", "let", "--seed", "-1"], "--seed"),
    (["compare", B_FIRST, "--seed", "-1"], "--seed"),
    (["evaluate", B_FIRST, "--policy", "reliable", "--set", "k=0"], "'k'"),
    (["evaluate", B_FIRST, "--policy", "hop", "--set", "samples=-1"], "'samples'"),
    (["evaluate", B_FIRST, "--policy", "dot", "--set", "delta=0"], "'delta'"),
    (["evaluate", B_FIRST, "--policy", "pi_tau", "--set", "tau=nan"], "'tau'"),
    (["evaluate", B_FIRST, "--policy", "ddp", "--set", "max_it=0"], "'max_it'"),
    (["evaluate", B_FIRST, "--policy", "marvel", "--set", "sample=maybe"], "'sample'"),
    (["scenario", "illustrative", "-o", "s.toml", "--tf", "nan"], "--tf"),
    (["scenario", "illustrative", "-o", "s.toml", "--tf", "-1"], "--tf"),
    (["scenario", "illustrative", "-o", "s.toml", "--fraction", "2"], "--fraction"),
    (["train", B_FIRST, "-o", "p.pt", "--checkpoint-every", "0"], "--checkpoint-every"),
    (["train", B_FIRST, "-o", "p.pt", "--decay-every", "0"], "--decay-every"),
    (["train", B_FIRST, "-o", "p.pt", "--threads", "0"], "--threads"),
    (["train", B_FIRST, "-o", "p.pt", "--heads", "3"], "--heads"),
    (["train", B_FIRST, "-o", "p.pt", "--lr", "nan"], "--lr"),
    (["train", B_FIRST, "-o", "p.pt", "--seed", "-1"], "--seed"),
    (["simulate", B_FIRST, "--workers", "0"], "--workers"),
    (["calibrate", "nowhere", "--seeds", "0"], "--seeds"),
])
def test_option_out_of_range(out, capsys, argv, name):
    refused(capsys, argv, name)
    nothing_in(out)


@pytest.mark.parametrize("plan", [["--plan"], []])
def test_suite_with_a_network_that_is_not_there(out, capsys, plan):
    # --plan used to project 929 cells for it; a run would have recorded itself first
    refused(capsys, ["bench", "suite", "-o", "runs", "--networks", "Nowhere", "--no-progress",
                     *plan], "Nowhere", "no such network")
    nothing_in(out)


def test_scenario_file_seed_out_of_range(out, inputs, capsys):
    text = Path(B_FIRST).read_text().replace("seed = 0", "seed = -1")
    assert "seed = -1" in text
    text = text.replace('network = "illustrative"', f'network = "{ILLUSTRATIVE}"')
    (inputs / "s.toml").write_text(text)
    refused(capsys, ["evaluate", str(inputs / "s.toml"), "--policy", "let"], "s.toml", "seed")
    nothing_in(out)


def test_every_numeric_policy_option_declares_its_range():
    import dataclasses

    from marvel_sumo.policies.base import _factory, available
    from marvel_sumo.validate import field_rules
    for name in available():
        if name == "oracle":
            continue
        factory = _factory(name)
        rules = field_rules(factory)
        for f in dataclasses.fields(factory):
            if f.init and f.type in ("int", "float", int, float):
                assert f.name in rules, f"policy {name!r}: option {f.name!r} declares no range"


# -- 2. output paths are checked before any work ----------------------------------------------

@pytest.mark.parametrize("target, reason", [
    ("/proc/s.toml", "cannot write"),
    ("file.txt/s.toml", "is not a folder"),
    ("folder", "is not a file"),
])
def test_unwritable_output_is_refused_first(out, capsys, target, reason):
    (out / "file.txt").write_text("x")
    (out / "folder").mkdir()
    refused(capsys, ["scenario", "illustrative", "-o", target], "--output", reason)
    assert sorted(p.name for p in out.iterdir()) == ["file.txt", "folder"]
    assert not list((out / "folder").iterdir())


def test_compare_checks_plot_format_and_policies_before_any_episode(out, capsys, monkeypatch):
    import marvel_sumo.cli.compare as compare
    ran = []
    monkeypatch.setattr(compare, "evaluate", lambda *a, **k: ran.append(a) or {})
    refused(capsys, ["compare", B_FIRST, "--plot", "chart.xyz"], "--plot", "xyz")
    refused(capsys, ["compare", B_FIRST, "--policies", "rollout", "nosuch", "--output", "c.json"],
            "nosuch")
    assert not ran
    nothing_in(out)


def test_atomic_writers_never_share_a_temporary(tmp_path):
    from marvel_sumo.atomic import write_text
    target = tmp_path / "same.json"
    errors = []

    def writer(tag: str) -> None:
        for i in range(100):
            try:
                write_text(target, f"{tag}{i}")
            except OSError as exc:  # pragma: no cover - the failure this test guards against
                errors.append(exc)

    threads = [threading.Thread(target=writer, args=(t,)) for t in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert [p.name for p in tmp_path.iterdir()] == ["same.json"]


# -- 3. silent data problems are errors -------------------------------------------------------

def _network_copy(inputs: Path) -> Path:
    folder = inputs / "illustrative"
    shutil.copytree(ILLUSTRATIVE, folder)
    return folder


def test_repeated_origin_block(out, inputs, capsys):
    folder = _network_copy(inputs)
    trips = folder / "illustrative_trips.tntp"
    lines = trips.read_text().splitlines()
    block = [i for i, line in enumerate(lines) if line.strip().startswith("Origin")][0]
    trips.write_text("\n".join(lines + lines[block:block + 2]) + "\n")
    refused(capsys, ["info", str(folder)], "illustrative_trips.tntp", "repeated")
    nothing_in(out)


def test_self_loop_link(out, inputs, capsys):
    folder = _network_copy(inputs)
    net = folder / "illustrative_net.tntp"
    lines = net.read_text().splitlines()
    row = next(i for i, line in enumerate(lines) if line.strip() and line.split()[0] == "1")
    fields = lines[row].split()
    fields[1] = fields[0]
    lines[row] = "\t" + "\t".join(fields)
    net.write_text("\n".join(lines) + "\n")
    refused(capsys, ["info", str(folder)], "illustrative_net.tntp", "self-loop")
    nothing_in(out)


def test_two_net_files_in_one_folder(out, inputs, capsys):
    folder = _network_copy(inputs)
    shutil.copy(folder / "illustrative_net.tntp", folder / "other_net.tntp")
    refused(capsys, ["info", str(folder)], "other_net.tntp")
    nothing_in(out)


def test_fetch_refuses_a_download_cut_short(tmp_path):
    import http.server

    from marvel_sumo.errors import MarvelError
    from marvel_sumo.network.fetch import fetch_network

    class Short(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Length", "1000")
            self.end_headers()
            self.wfile.write(b"<NUMBER OF ZONES> 1\n")

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Short)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        with pytest.raises(MarvelError, match="cut short"):
            fetch_network("SiouxFalls", tmp_path / "nets",
                          base_url=f"http://127.0.0.1:{server.server_port}")
    finally:
        server.shutdown()
    assert not (tmp_path / "nets").exists()


# -- 4. checkpoints ---------------------------------------------------------------------------

def _edited_checkpoint(path: Path, edit) -> Path:
    import torch
    payload = torch.load(POLICY, map_location="cpu", weights_only=True)
    edit(payload)
    torch.save(payload, path)
    return path


def test_random_bytes_are_not_a_checkpoint(out, inputs, capsys):
    (inputs / "noise.pt").write_bytes(np.random.default_rng(0).bytes(4096))
    err = refused(capsys, ["evaluate", B_FIRST, "--policy", "marvel", "--checkpoint",
                           str(inputs / "noise.pt"), "--episodes", "2"], "noise.pt",
                  "not a checkpoint")
    assert "pickled code" not in err
    nothing_in(out)


def test_nan_weights_are_refused(out, inputs, capsys):
    def poison(payload):
        name = next(iter(payload["state_dict"]))
        payload["state_dict"][name] = payload["state_dict"][name].clone().fill_(float("nan"))
    path = _edited_checkpoint(inputs / "nan.pt", poison)
    refused(capsys, ["evaluate", B_FIRST, "--policy", "marvel", "--checkpoint", str(path),
                     "--episodes", "2"], "nan.pt", "NaN")
    nothing_in(out)


@pytest.mark.parametrize("field, value", [("node_dim", None), ("heads", 0), ("dot_bins", 0),
                                          ("embedding_starts", "many")])
def test_hand_edited_card_fields(out, inputs, capsys, field, value):
    def edit(payload):
        card = json.loads(payload["card"])
        if value is None:
            del card["model"][field]
        else:
            card["model"][field] = value
        payload["card"] = json.dumps(card)
    path = _edited_checkpoint(inputs / "card.pt", edit)
    refused(capsys, ["evaluate", B_FIRST, "--policy", "marvel", "--checkpoint", str(path),
                     "--episodes", "2"], "card.pt", f"model.{field}")
    nothing_in(out)


def test_checkpoint_of_another_network_needs_permission(out, inputs, capsys):
    def elsewhere(payload):
        card = json.loads(payload["card"])
        card["network"] = "SiouxFalls"
        payload["card"] = json.dumps(card)
    path = _edited_checkpoint(inputs / "sf.pt", elsewhere)
    refused(capsys, ["evaluate", B_FIRST, "--policy", "marvel", "--checkpoint", str(path),
                     "--episodes", "2"], "sf.pt", "--allow-other-network")
    assert main(["evaluate", B_FIRST, "--policy", "marvel", "--checkpoint", str(path),
                 "--episodes", "2", "--allow-other-network", "--json"]) == 0
    nothing_in(out)


def test_resume_onto_another_networks_checkpoint(out, capsys):
    def elsewhere(payload):
        card = json.loads(payload["card"])
        card["network"] = "SiouxFalls"
        payload["card"] = json.dumps(card)
    before = _edited_checkpoint(out / "p.pt", elsewhere).read_bytes()
    refused(capsys, ["train", B_FIRST, "-o", "p.pt", "--resume", "--episodes", "1"],
            "p.pt", "SiouxFalls")
    assert (out / "p.pt").read_bytes() == before
    assert [p.name for p in out.iterdir()] == ["p.pt"]


# -- 5. signals and children ------------------------------------------------------------------

def test_stale_staging_folders_are_cleaned(tmp_path):
    from marvel_sumo.children import clean_stale, staging_dir
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".bundle.staging-{dead.pid}-abc"
    stale.mkdir()
    mine = staging_dir(tmp_path, "bundle")
    assert not stale.exists() and mine.is_dir()
    assert clean_stale(tmp_path) == []  # this process is alive: its folder stays


def test_sigterm_stops_a_command_like_ctrl_c(tmp_path):
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        child = subprocess.Popen([*CLI, "evaluate", B_FIRST, "--policy", "rollout",
                                  "--episodes", "100000"],
                                 stdout=subprocess.DEVNULL, stderr=stderr, text=True,
                                 cwd=tmp_path)
        deadline = time.monotonic() + 120
        while "rollout on" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.2)  # until its progress bar shows: the episodes are running
        child.send_signal(signal.SIGTERM)
        child.wait(timeout=60)
    err = log.read_text()
    assert child.returncode == 130, err
    assert err.strip().splitlines()[-1].endswith("interrupted")


@pytest.mark.sumo
def test_sigterm_to_simulate_leaves_no_child_process(tmp_path):
    psutil = pytest.importorskip("psutil")
    child = subprocess.Popen([*CLI, "simulate", B_FIRST,
                              "--episodes", "200", "--workers", "2"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             cwd=tmp_path)
    parent = psutil.Process(child.pid)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(parent.children(recursive=True)) < 3:
        time.sleep(0.2)
    descendants = parent.children(recursive=True)
    assert len(descendants) >= 3, "the forkserver and two workers did not start"
    time.sleep(1.0)
    child.send_signal(signal.SIGTERM)
    child.communicate(timeout=120)
    assert child.returncode == 130
    _, alive = psutil.wait_procs(descendants, timeout=30)
    assert not alive, [p.cmdline()[:3] for p in alive]


@pytest.mark.sumo
def test_a_damaged_cached_bundle_is_rebuilt(tmp_path, monkeypatch, b_first):
    from marvel_sumo.sumo import cached_bundle
    from marvel_sumo.sumo.bundle import MAP_FILE
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    first = cached_bundle(b_first.network)
    (first.directory / MAP_FILE).write_text("{ not json")
    again = cached_bundle(b_first.network)
    assert again.directory == first.directory and again.document == first.document


# -- 6. convert never silently replaces a bundle ----------------------------------------------

@pytest.mark.sumo
def test_convert_keeps_an_existing_bundle_without_force(out, capsys):
    assert main(["convert", "illustrative", "-o", "bundle"]) == 0
    (out / "bundle" / "calibration.json").write_text("{}")
    capsys.readouterr()
    refused(capsys, ["convert", "illustrative", "-o", "bundle"], "--force", "bundle")
    assert (out / "bundle" / "calibration.json").read_text() == "{}"


# -- 7. what a user sees ----------------------------------------------------------------------

def test_summaries_record_options_and_explain_the_score(out, capsys):
    assert main(["evaluate", B_FIRST, "--policy", "pi_tau", "--set", "tau=0.6",
                 "--episodes", "50", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["options"] == {"tau": 0.6}
    assert main(["evaluate", B_FIRST, "--policy", "pi_tau", "--set", "tau=0.6",
                 "--episodes", "50"]) == 0
    text = capsys.readouterr().out
    assert "pi_tau (tau=0.6)" in text and "team SOTA = J" in text and "time unit" in text
    assert main(["compare", B_FIRST, "--policies", "let", "--episodes", "20", "--plot",
                 "c.svg"]) == 0
    assert "wrote c.svg" in capsys.readouterr().out


def test_json_on_networks_list_and_scenario(out, capsys):
    assert main(["networks", "list", "--json"]) == 0
    assert "networks" in json.loads(capsys.readouterr().out)
    assert main(["scenario", "illustrative", "-o", "s.toml", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["output"] == "s.toml"


# -- 8. what a policy is shown ----------------------------------------------------------------

def test_policies_get_a_derived_seed_and_read_only_knowledge(b_first):
    from marvel_sumo.engine.graph import GraphEngine

    class Prying:
        name = "prying"
        seeds: list[int] = []

        def reset(self, scenario, seed):
            self.seeds.append(seed)

        def decide(self, obs):
            with pytest.raises(ValueError):
                obs.knowledge.state[0] = 1
            assert not hasattr(obs.knowledge, "reveal")
            own = obs.knowledge.copy()
            own.reveal(np.array([0]), np.ones(len(own.state), dtype=bool))
            return int(obs.choices[0])

    policy = Prying()
    episode_seed = 12345
    GraphEngine().run_episode(b_first, policy, episode_seed)
    assert policy.seeds and policy.seeds[0] != episode_seed
