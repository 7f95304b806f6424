"""The command line's own types, light enough to load before anything else: the program name,
the usage error (exit 2) and the parser that raises it instead of exiting."""

from __future__ import annotations

import argparse

__all__ = ["PROG", "Parser", "UsageError"]

PROG = "alts-pin"


class UsageError(Exception):
    """A command-line usage error (argparse's own, or ours): exit code 2."""


class Parser(argparse.ArgumentParser):
    # argparse prints the usage and exits; we want one line and a return code instead.
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)
