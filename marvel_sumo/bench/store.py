"""The suite's folder: one finished cell = ``cells/<key>.npy`` + ``cells/<key>.json``, written
atomically, the JSON last (it is the mark that the cell is complete).

``<key>.npy`` holds the cell's per-episode on-time matrix (episodes × robots, uint8), from which
team scores and paired differences between policies of a case are computed. ``suite.json``
records every run that wrote into the folder (command, commit, time), newest last.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
import time
from functools import cached_property
from pathlib import Path

import numpy as np

from marvel_sumo.atomic import write_text, write_with
from marvel_sumo.errors import MarvelError


class CellStore:
    """Finished cells under ``folder/cells``."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.cells = self.folder / "cells"
        self.cells.mkdir(parents=True, exist_ok=True)
        self._started: str | None = None  # the start of the run this process recorded

    @cached_property
    def commit(self) -> str:
        """The commit the cells written by this process come from."""
        return git_commit()

    def has(self, key: str) -> bool:
        return (self.cells / f"{key}.json").is_file() and (self.cells / f"{key}.npy").is_file()

    def done(self) -> set[str]:
        return {p.stem for p in self.cells.glob("*.json") if self.has(p.stem)}

    def put(self, record: dict, on_time: np.ndarray) -> None:
        key = record["key"]
        buffer = io.BytesIO()
        np.save(buffer, np.ascontiguousarray(on_time, dtype=np.uint8))
        data = buffer.getvalue()
        write_with(self.cells / f"{key}.npy", lambda path: path.write_bytes(data))
        write_text(self.cells / f"{key}.json", json.dumps(record, indent=1))

    def record(self, key: str) -> dict:
        path = self.cells / f"{key}.json"
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise MarvelError(f"{path}: unreadable cell record ({exc})") from None

    def on_time(self, key: str) -> np.ndarray:
        return np.load(self.cells / f"{key}.npy")

    def records(self) -> list[dict]:
        return [self.record(key) for key in sorted(self.done())]

    # -- the runs that wrote here ----------------------------------------------------------
    @property
    def manifest_path(self) -> Path:
        return self.folder / "suite.json"

    def runs(self) -> list[dict]:
        if not self.manifest_path.is_file():
            return []
        return json.loads(self.manifest_path.read_text()).get("runs", [])

    def add_run(self, config: dict, keys: list[str]) -> None:
        """Record a run: its command, commit, configuration and the keys of its cells (the
        cells this process writes carry the same commit)."""
        run = {"command": command_line(), "commit": self.commit, "started": _now(),
               "config": config, "cells": sorted(keys)}
        write_text(self.manifest_path, json.dumps({"runs": [*self.runs(), run]}, indent=1))
        self._started = run["started"]

    def finish_run(self, computed: int, wall_s: float) -> None:
        """Record on this process's run (the last `add_run`) how many cells it computed and
        its wall time, once every cell is done (a run cut short keeps only its start)."""
        runs = self.runs()
        for run in reversed(runs):
            if run["started"] == self._started:
                run.update(computed=int(computed), wall_s=round(float(wall_s), 1))
                break
        write_text(self.manifest_path, json.dumps({"runs": runs}, indent=1))


def command_line() -> str:
    """The command as typed (``marvel-sumo bench suite ...``)."""
    program = Path(sys.argv[0]).name
    program = "marvel-sumo" if program in ("marvel-sumo", "__main__.py", "-m") else program
    return " ".join([program, *sys.argv[1:]])


def git_commit() -> str:
    """``HEAD`` of the checkout the package runs from, ``+dirty`` with uncommitted changes."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
