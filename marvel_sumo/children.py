"""Child processes and staging folders that never outlive the command that made them.

- SIGTERM is handled like Ctrl-C (`handle_sigterm`): the running child programs are terminated
  and ``KeyboardInterrupt`` unwinds the command, so every ``finally`` (pool shutdown, temporary
  folder removal) runs.
- A child program (netconvert, od2trips, sumo) is started by `run_child`, which registers it
  for that termination and asks Linux to kill it if its parent dies without cleaning up
  (``prctl(PR_SET_PDEATHSIG, SIGKILL)``, e.g. after ``kill -9``).
- A worker process of a pool calls `worker_init(parent_pid)`: it ignores Ctrl-C (the parent
  shuts the pool down) and exits as soon as the parent process is gone.
- Staging folders carry their creator's process id (`staging_dir`), so `clean_stale` can remove
  the ones whose creator died (a killed ``convert`` or ``networks fetch``) on the next run.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

_RUNNING: set[subprocess.Popen] = set()
_LOCK = threading.Lock()
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In a freshly forked child: be killed when the parent dies (Linux; a no-op elsewhere)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass


def run_child(command: list[str], **options) -> subprocess.CompletedProcess:
    """``subprocess.run(command, **options)`` for a child that dies with this process."""
    with subprocess.Popen(command, preexec_fn=_die_with_parent, **options) as child:
        with _LOCK:
            _RUNNING.add(child)
        try:
            stdout, stderr = child.communicate()
        except BaseException:
            child.kill()
            raise
        finally:
            with _LOCK:
                _RUNNING.discard(child)
    return subprocess.CompletedProcess(command, child.returncode, stdout, stderr)


def terminate_children() -> None:
    """Terminate every child program `run_child` is waiting for."""
    with _LOCK:
        running = list(_RUNNING)
    for child in running:
        try:
            child.terminate()
        except OSError:
            pass


def _on_sigterm(signum, frame) -> None:
    terminate_children()
    raise KeyboardInterrupt


def handle_sigterm() -> None:
    """Make SIGTERM behave like Ctrl-C in this process (only the main thread may set it)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)


def worker_init(parent_pid: int) -> None:
    """Pool-worker start-up: ignore Ctrl-C and exit when process ``parent_pid`` is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()

    def watch() -> None:
        while True:
            time.sleep(1.0)
            try:
                os.kill(parent_pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:
                pass

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def staging_dir(parent: Path, name: str) -> Path:
    """A new hidden folder in ``parent`` for building ``name``, tagged with this process id."""
    parent.mkdir(parents=True, exist_ok=True)
    clean_stale(parent, name)
    return Path(tempfile.mkdtemp(prefix=f".{name}.staging-{os.getpid()}-", dir=parent))


def clean_stale(parent: Path, name: str | None = None) -> list[Path]:
    """Remove staging folders in ``parent`` (for ``name``, or any) whose creating process is gone."""
    pattern = re.compile(rf"^\.{re.escape(name) if name else '.+'}\.staging-(\d+)-")
    removed = []
    if not parent.is_dir():
        return removed
    for child in parent.iterdir():
        match = pattern.match(child.name)
        if match and child.is_dir() and not _alive(int(match.group(1))):
            shutil.rmtree(child, ignore_errors=True)
            removed.append(child)
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
