"""One validation layer: every numeric option and hyper-parameter declares its range.

A `Range` says which numbers an option accepts (whole or real, bounds open or closed; reals must
always be finite). It is declared once, where the option lives:

- on a dataclass field (policy hyper-parameters, `TrainConfig`) with ``ranged(default, ...)``,
  which stores the range in the field's metadata; `check_fields` checks a dict of values against
  them;
- on a command-line option with ``type=option_type(Range(...))`` (or the ready-made ``COUNT``,
  ``SEED``, ...), so argparse reports a violation as one line naming the option.

Output paths are checked the same way before any work starts (`check_output`), so a long run
never fails at its very end because its file cannot be written.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from marvel_sumo.errors import MarvelError

#: Seeds are non-negative and fit numpy's 32-bit seed words (an episode seed is ``s << 32 | k``).
SEED_LIMIT = 2 ** 32 - 1


class OptionError(MarvelError):
    """An option value outside its declared range: names the option, the range and the value."""


@dataclass(frozen=True)
class Range:
    """The numbers an option accepts: ``low ≤ x ≤ high`` (``<`` where open), finite reals.

    ``integer`` asks for a whole number. A bound of ``None`` is no bound.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def describe(self) -> str:
        kind = "a whole number" if self.integer else "a finite number"
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {_number(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {_number(self.high)}")
        return kind + (" " + " and ".join(parts) if parts else "")

    def check(self, value: Any) -> Any:
        """``value`` if it is in range; raises ``ValueError`` with the reason otherwise."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"must be {self.describe()}, got {value!r}")
        if self.integer and not isinstance(value, int):
            if not (math.isfinite(value) and float(value).is_integer()):
                raise ValueError(f"must be {self.describe()}, got {value!r}")
            value = int(value)
        if not math.isfinite(value):
            raise ValueError(f"must be {self.describe()}, got {value!r}")
        too_low = self.low is not None and (value < self.low or (self.low_open and value == self.low))
        too_high = self.high is not None and (value > self.high or
                                              (self.high_open and value == self.high))
        if too_low or too_high:
            raise ValueError(f"must be {self.describe()}, got {value!r}")
        return value


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


COUNT = Range(1, integer=True)                     # episodes, workers, seeds to run, ...
NON_NEGATIVE_INT = Range(0, integer=True)
SEED = Range(0, SEED_LIMIT, integer=True)
POSITIVE = Range(0, low_open=True)                 # a finite real > 0
NON_NEGATIVE = Range(0)
PROBABILITY = Range(0, 1)                          # a share or a probability


def ranged(default: Any, low: float | None = None, high: float | None = None, *,
           low_open: bool = False, high_open: bool = False, integer: bool | None = None,
           choices: Iterable[Any] | None = None) -> Any:
    """A dataclass field with ``default`` whose range (or set of choices) is declared beside it."""
    if choices is not None:
        return dataclasses.field(default=default, metadata={"choices": tuple(choices)})
    if integer is None:
        integer = isinstance(default, int) and not isinstance(default, bool)
    return dataclasses.field(default=default, metadata={
        "range": Range(low, high, low_open, high_open, integer)})


def field_rules(cls: type) -> dict[str, dict]:
    """Field name -> its metadata (``range`` or ``choices``), for the init fields that declare one."""
    return {f.name: dict(f.metadata) for f in dataclasses.fields(cls)
            if f.init and ("range" in f.metadata or "choices" in f.metadata)}


def check_value(rules: dict, value: Any) -> Any:
    """``value`` checked against one field's rules (a finite-number check where none is declared)."""
    if "choices" in rules:
        if value not in rules["choices"]:
            raise ValueError(f"must be one of {', '.join(map(repr, rules['choices']))}, "
                             f"got {value!r}")
        return value
    if "range" in rules:
        return rules["range"].check(value)
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"must be a finite number, got {value!r}")
    return value


def check_fields(cls: type, values: dict[str, Any], label) -> dict[str, Any]:
    """``values`` (field -> value) checked against the ranges ``cls`` declares on its fields.

    ``label(name)`` says how the option is named to the user (``"--lr"``, ``"policy 'dot': option
    'delta'"``). Tuples are checked element by element. Raises one `OptionError`.
    """
    rules = field_rules(cls)
    checked = {}
    for name, value in values.items():
        rule = rules.get(name, {})
        try:
            if isinstance(value, tuple):
                if not value:
                    raise ValueError("must not be empty")
                checked[name] = tuple(check_value(rule, v) for v in value)
            else:
                checked[name] = check_value(rule, value)
        except ValueError as exc:
            raise OptionError(f"{label(name)} {exc}") from None
    return checked


def option_type(rule: Range, parse=None):
    """An argparse ``type=`` that parses a number and checks it against ``rule``."""
    parse = parse or (int if rule.integer else float)

    def convert(text: str):
        try:
            value = parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {rule.describe()}, got {text!r}") from None
        try:
            return rule.check(value)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    convert.__name__ = rule.describe()
    return convert


count = option_type(COUNT)
seed = option_type(SEED)
positive = option_type(POSITIVE)
non_negative = option_type(NON_NEGATIVE)
probability = option_type(PROBABILITY)


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (``prog: error: ...``), exit status 2."""

    def error(self, message: str):  # noqa: D401 (argparse's signature)
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def check_output(path: str | Path, option: str, *, kind: str = "file",
                 formats: Iterable[str] | None = None) -> Path:
    """Check, before any work, that ``path`` can be written as a ``kind`` ("file" or "folder").

    The nearest existing ancestor must be a folder we can create files in (tried with a temporary
    file that is removed at once); an existing ``path`` must be of the right kind; with
    ``formats``, the suffix must be one of them. Raises one `OptionError` naming the option.
    """
    path = Path(path)
    if formats is not None:
        formats = tuple(formats)
        suffix = path.suffix.lstrip(".").lower()
        if suffix not in formats:
            raise OptionError(f"{option} {path}: unsupported format {suffix or '(none)'!r} "
                              f"(use one of: {', '.join(formats)})")
    if path.exists():
        if kind == "file" and not path.is_file():
            raise OptionError(f"{option} {path}: exists and is not a file")
        if kind == "folder" and not path.is_dir():
            raise OptionError(f"{option} {path}: exists and is not a folder")
    ancestor = (path if kind == "folder" and path.is_dir() else path.parent).absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OptionError(f"{option} {path}: {ancestor} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=ancestor, prefix=".marvel-write-check-"):
            pass
    except OSError as exc:
        raise OptionError(f"{option} {path}: cannot write in {ancestor} "
                          f"({exc.strerror or exc})") from None
    if path.exists() and kind == "file" and not os.access(path, os.W_OK):
        raise OptionError(f"{option} {path}: the file is not writable")
    return path


def plot_formats() -> tuple[str, ...]:
    """The file formats matplotlib can write (png, svg, pdf, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase
    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))
