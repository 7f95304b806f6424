"""`alts-pin` command line: argv in, text and files out, one-line errors.

Every user error (AltsPinError, bad options, unwritable files) ends as exactly one line
`alts-pin: error: ...` on stderr: exit code 2 for bad command-line usage, 1 for bad input data
(unknown robot, malformed URDF, unreachable point, ...). Bugs still show their traceback.
One module per sub-command: `robots`, `plan`, `show`, `reproduce`; `common` holds what they share.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
import warnings
from collections.abc import Sequence

# One BLAS thread unless the user sets another number: OpenBLAS starts its thread pool when
# numpy is imported, and the idle threads spin through start-up (~0.24 CPU-s on 2 cores); the
# planner runs BLAS on one thread anyway (threadpoolctl), so no result changes.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from ..errors import AltsPinError  # noqa: E402
from .base import PROG, Parser, UsageError  # noqa: E402

__all__ = ["main"]


class _Version(argparse.Action):
    """--version: the installed version, read only when asked (importlib.metadata costs
    ~40 ms of every start-up)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        from importlib import metadata

        print(f"{PROG} {metadata.version('alts-pin')}")
        parser.exit()


def _build_parser() -> Parser:
    p = Parser(prog=PROG, description="Via-point trajectory learning on Pinocchio robots.")
    p.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    # the sub-commands load the library: here, inside main's handlers, so that Ctrl-C while
    # the program starts is the one line "interrupted" and not a traceback
    from . import plan, reproduce, robots, show

    for command in (robots, plan, show, reproduce):
        command.add_parser(sub)
    return p


# ---- entry point -------------------------------------------------------------------------
_VALUE_OPTIONS = ("--start", "--goal", "--via-point")
_NEGATIVE = re.compile(r"^-\d|^-\.\d")


def _join_negative_values(argv: list[str]) -> list[str]:
    # argparse takes "--start -0.1,0.2" for two options; glue a value that starts with a minus
    # sign and a digit to its option ("--start=-0.1,0.2").
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _VALUE_OPTIONS and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _error(message: str, code: int) -> int:
    first = " ".join(str(message).split())  # one line, whatever the message held
    print(f"{PROG}: error: {first}", file=sys.stderr)
    return code


class _TolerantStdout:
    """stdout that a reader may close (`alts-pin plan … | head -1`): the command goes on and
    writes its files; what it would still print is dropped."""

    def __init__(self, stream) -> None:
        self._stream, self._broken = stream, False

    def write(self, text: str) -> int:
        if not self._broken:
            try:
                return self._stream.write(text)
            except BrokenPipeError:
                self._close()
        return len(text)

    def flush(self) -> None:
        if not self._broken:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._close()

    def _close(self) -> None:
        self._broken = True
        with contextlib.suppress(OSError, ValueError):  # and no complaint when Python exits
            os.dup2(os.open(os.devnull, os.O_WRONLY), self._stream.fileno())

    def __getattr__(self, name: str) -> object:
        return getattr(self._stream, name)


@contextlib.contextmanager
def _quiet_numpy():
    import numpy as np

    with np.errstate(all="ignore"):
        yield


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 bad input, 2 bad usage, 3 a plan
    that is not safe to run with --strict, 130 interrupted)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    stdout, sys.stdout = sys.stdout, _TolerantStdout(sys.stdout)
    try:
        return _run(args_list)
    finally:
        sys.stdout.flush()
        sys.stdout = stdout


def _run(args_list: list[str]) -> int:
    try:
        parser = _build_parser()
        args = parser.parse_args(_join_negative_values(args_list))
        if args.command is None:
            raise UsageError(
                "choose a command: robots, plan, show or reproduce (see alts-pin --help)"
            )
        # no numpy or library RuntimeWarning on the user's terminal: what matters is checked
        # and said in one line (a diverging plan is a PlanError, a bad option a ConfigError)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            with _quiet_numpy():
                return args.func(args)
    except UsageError as exc:
        return _error(str(exc), 2)
    except AltsPinError as exc:
        return _error(str(exc), 1)
    except OSError as exc:
        return _error(f"{exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), 1)
    except KeyboardInterrupt:
        return _error("interrupted", 130)
    except SystemExit as exc:  # --help / --version: argparse's normal exits
        return exc.code if isinstance(exc.code, int) else 0


if __name__ == "__main__":
    sys.exit(main())
