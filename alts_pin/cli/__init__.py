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
import signal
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
from .terminal import Stream, printable  # noqa: E402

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
    first = " ".join(printable(str(message)).split())  # one line, whatever the message held
    print(f"{PROG}: error: {first}", file=sys.stderr)
    return code


@contextlib.contextmanager
def _quiet_numpy():
    import numpy as np

    with np.errstate(all="ignore"):
        yield


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 bad input, 2 bad usage, 3 a plan
    that is not safe to run with --strict, 130 interrupted)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = Stream(streams[0]), Stream(streams[1], keep_cr=True)
    with _file_size_limit_as_error():
        try:
            code = _run(args_list)
            sys.stdout.flush()
            failed = sys.stdout.error
            if failed is not None:  # the files are written; what was lost is said
                code = code or _error(f"stdout: {failed.strerror or failed}", 1)
            return code
        finally:
            sys.stdout.flush()
            sys.stdout, sys.stderr = streams


@contextlib.contextmanager
def _file_size_limit_as_error():
    """A file size limit (ulimit -f) as an OSError (EFBIG) naming the file, not a SIGXFSZ that
    kills the process and leaves a partial file."""
    try:
        previous = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    except (AttributeError, ValueError, OSError):  # no such signal, or not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGXFSZ, previous)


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
    except OSError as exc:  # the file first, as the shell's tools say it
        where = f"{exc.filename}: " if exc.filename else ""
        return _error(f"{where}{exc.strerror or exc}", 1)
    except MemoryError:
        return _error("out of memory: ask for less (fewer steps, joints, rollouts or meshes)", 1)
    except KeyboardInterrupt:
        return _error("interrupted", 130)
    except SystemExit as exc:  # --help / --version: argparse's normal exits
        return exc.code if isinstance(exc.code, int) else 0


if __name__ == "__main__":
    sys.exit(main())
