"""Command-line arguments as dynval reads them: a parser whose usage errors are one-line DynvalErrors, and
the value parsers several commands share (finite numbers, whole numbers >= 1, comma lists)."""

from __future__ import annotations

import argparse

from .errors import SettingsError


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (exit 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise SettingsError(f"{self.prog}: {message}")


def csv_list(text: str) -> list[str]:
    """``a,b, c`` -> ``["a", "b", "c"]`` (empty items dropped)."""
    return [t.strip() for t in text.split(",") if t.strip()]


def number(text: str | None, name: str) -> float | None:
    """The value of ``--name`` as a finite number (None when not given), else a SettingsError."""
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise SettingsError(f"--{name} must be a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise SettingsError(f"--{name} must be finite, got {text!r}")
    return value


def whole_number_option(text: str, name: str) -> int:
    """The value of ``--name`` as a whole number >= 1, else a SettingsError (e.g. --threads, --workers)."""
    try:
        value = int(text)
    except ValueError:
        raise SettingsError(f"--{name} must be a whole number, got {text!r}") from None
    if value < 1:
        raise SettingsError(f"--{name} must be >= 1, got {value}")
    return value
