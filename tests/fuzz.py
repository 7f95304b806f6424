"""A fuzz pass over the command line, the URDF loader and the public API: random and mutated
inputs.

Every case must end as a result or as our own error: for the CLI an exit code 0, 1, 2 or 3 and,
when not 0, exactly one line `alts-pin: error: …` on stderr; for the loader a Robot or a
RobotError; for the API a value or an AltsPinError. Families: mutated command lines, small
damaged URDFs, and (tests/fuzz_hostile.py) hostile URDF structure (DTDs, entities, nesting, size,
tree defects, encodings, device meshes), API calls with odd arguments, result files of any JSON
shape, and joint names that try to break the CSV and YAML exports. Anything else (another
exception, a hang past the case's time bound, a result with NaN, an export that does not read
back) is a finding. Run as `python tests/fuzz.py --cases 10000` for a long pass; tests/test_fuzz.py
runs a short one in `make test`. Memory is capped (RLIMIT_AS) so that unbounded work shows as
a finding instead of exhausting the machine.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import random
import resource
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import fuzz_hostile as hostile  # noqa: E402  (the families of issue 22, beside this file)

# command lines a user types; the fuzzer mutates them (each plans little, so a case is fast)
SEEDS = [
    "plan --urdf scara --via 1.5 --method ilwr-pi2 --updates 3",
    "plan --urdf scara --task two-via --method alts --updates 4 --set patience=1",
    "plan --urdf planar10 --via 1.25 --updates 2 --basis 6 --noise 10 --set anneal=0.05",
    "plan --urdf ur5 --via 1.5 --task-only",
    "plan --urdf ur5 --via 0.3 --method lwr-pi2 --updates 2 --json OUT/r.json",
    "plan --urdf scara --start 0,0,0,0 --goal 0.5,0.5,0,0 --via-point 0.2,0.3,0,0 --via 2 "
    "--updates 2",
    "plan --urdf scara --via 1.5 --updates 2 --seed 3 --ik-seed 2 --set goal_scaling=false",
    "plan --urdf URDF --start 0,0,0 --goal 0.5,0.5,0.5 --updates 2 --duration 2 --dt 0.02",
    "show OUT/r.json",
    "robots",
    "reproduce --robot scara --quick --seeds 1 --via-times 1.5 --methods ilwr-pi2 --updates 2 "
    "--jobs 1 --no-figures --quiet --out OUT/sweep",
]
TOKENS = [
    "--via", "--updates", "--seed", "--ik-seed", "--duration", "--dt", "--set", "--basis",
    "--noise", "--rollouts", "--start", "--goal", "--via-point", "--joints", "--json", "--task",
    "--method", "--frame", "--demo", "--html", "--plot", "--cartesian", "--task-only", "--quiet",
]  # fmt: skip
VALUES = [
    "-1", "0", "1", "1.5", "1e-9", "1e-300", "1e300", "-0", "nan", "inf", "-inf", "", ",", "0,,0",
    "a", "1:2:1e-9", "1e7", "9" * 30, "0x10", " ", "é", "0,0,0,0", "1,2", "q1,q2",
    "anneal=2", "noise=1e300", "tau_x=1e-9", "ridge=1e308", "eliteness=1e308", "alpha_x=1e300",
    "basis=0", "updates=3.5", "two-via", "one-via", "alts", "ilwr-pi2", "OUT/x.json", "OUT",
    "/dev/null", "/nonexistent/x.json", "scara", "ur5", "planar10", "nosuch",
]  # fmt: skip


NUMBERS = ["-1", "0", "1", "2", "3", "1.5", "0.3", "1e-9", "1e-300", "1e300", "nan", "inf",
           "-inf", "1e7", "0.5", "5", "100000000", "-0", "1.25"]  # fmt: skip
POINTS = ["0,0,0,0", "0.5,0.5,0,0", "0,,0,0", ",", "0,0,0", "1e308,0,0,0", "nan,0,0,0", "0.3,0.1",
          "0.3,0.1,0.4", "5,5,5", "0,0,0,0,0,0", "-3.2,0,0,0"]  # fmt: skip
SETS = ["anneal=2", "noise=1e300", "tau_x=1e-9", "ridge=1e308", "eliteness=1e308",
        "alpha_x=1e300", "basis=0", "updates=3.5", "tau_x=0.01", "rho=0.3", "goal_scaling=maybe",
        "goal_scaling=false", "patience=1", "stall=1", "elites=20", "reuse=9", "rollouts=2",
        "width_floor=1e-9", "tau=none", "alpha_h=1e4", "x=1"]  # fmt: skip
TYPED = {
    **dict.fromkeys(["--via", "--updates", "--seed", "--ik-seed", "--duration", "--dt",
                     "--basis", "--noise", "--rollouts", "--seeds", "--jobs"], NUMBERS),
    **dict.fromkeys(["--start", "--goal", "--via-point", "--ik-from", "--acceleration-limit",
                     "--via-tolerance"], POINTS),
    "--set": SETS,
    "--joints": ["q1,q2,q3", ",", "q1,,q2", "q1,q1", "nosuch", "q4", "q1,q2,q3,q4"],
    "--method": ["alts", "ilwr-pi2", "lwr-pi2", "ilwr-exact", "alts-exact", "nope"],
    "--task": ["one-via", "two-via", "three-via"],
    "--json": ["OUT/a.json", "OUT", "", "/dev/null", "OUT/sub/b.json", "/proc/x/y.json"],
    "--csv": ["OUT/a.csv", "OUT/a.json", "/dev/full"],
    "--trajectory": ["OUT/t.yaml", "OUT/t.json", "OUT"],
    "--frame": ["ee", "tool0", "base_link", "nosuch", ""],
    "--via-times": ["1.5", "1:2:1e-9", "1.25:1.45:0.1", "x", "1,1,1"],  # a 15-time grid × 5 seeds
    # × 2 profiles is a real 150-run sweep, ~20 s on a loaded machine: not a hang, left out
    "--methods": ["alts", ",", "alts,nope", "ilwr-exact"],
}  # fmt: skip


def _value(rng: random.Random, option: str) -> str:
    pool = TYPED.get(option)
    return rng.choice(pool) if pool and rng.random() < 0.85 else rng.choice(VALUES)


def _pairs(argv: list[str]) -> tuple[list[str], list[list[str]]]:
    """The command (and positional arguments) and its options as [--opt(, value)] groups."""
    head, groups = [], []
    for a in argv:
        if a.startswith("--"):
            groups.append([a])
        elif groups and len(groups[-1]) == 1:
            groups[-1].append(a)
        else:
            head.append(a)
    return head, groups


def _mutate(rng: random.Random, argv: list[str]) -> list[str]:
    """Mostly well-formed command lines with odd values (what reaches the library), sometimes
    a raw edit of the words (what reaches the parser)."""
    head, groups = _pairs(argv)
    for _ in range(rng.randint(1, 3)):
        op = rng.random()
        valued = [g for g in groups if len(g) == 2]
        if op < 0.45 and valued:
            g = rng.choice(valued)
            g[1] = _value(rng, g[0])
        elif op < 0.75:
            opt = rng.choice(TOKENS)
            groups.insert(rng.randrange(len(groups) + 1), [opt, _value(rng, opt)])
        elif op < 0.85 and groups:
            del groups[rng.randrange(len(groups))]
        else:
            flat = head + [a for g in groups for a in g]
            i = rng.randrange(len(flat) + 1)
            flat[i:i] = [rng.choice(TOKENS + VALUES)]
            head, groups = _pairs(flat)
    return head + [a for g in groups for a in g]


def _urdf(rng: random.Random) -> str:
    """A small URDF, often damaged: truncated, wrong tags, huge or non-finite numbers, no limits,
    cycles, mimic chains, zero axes."""
    n = rng.randint(1, 4)
    num = lambda: rng.choice(["0", "1", "0.1", "-1", "1e308", "nan", "inf", "1e-300", "x", ""])  # noqa: E731
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = []
    for k in range(n):
        parent = rng.choice([k, k, k, n]) if rng.random() < 0.1 else k  # sometimes a cycle
        kind = rng.choice(["revolute", "revolute", "prismatic", "continuous", "fixed", "bogus"])
        axis = rng.choice(["0 0 1", "0 0 1", "0 0 0", "1 0", f"{num()} 0 1"])
        lim = (
            f'<limit lower="{num()}" upper="{num()}" velocity="{num()}" effort="1"/>'
            if rng.random() < 0.8
            else ""
        )
        mimic = (
            f'<mimic joint="j{k - 1}" multiplier="{num()}"/>' if k and rng.random() < 0.2 else ""
        )
        joints.append(
            f'<joint name="j{k}" type="{kind}"><parent link="l{parent}"/><child link="l{k + 1}"/>'
            f'<origin xyz="0 0 {num()}"/><axis xyz="{axis}"/>{lim}{mimic}</joint>'
        )
    text = f'<robot name="fz">{links}{"".join(joints)}</robot>'
    if rng.random() < 0.15:
        text = text[: rng.randrange(len(text))]
    if rng.random() < 0.1:
        text = text.replace("joint", rng.choice(["joint", "jont", "link"]), 1)
    return text


def _cli_case(argv: list[str], out: Path) -> str | None:
    """None if the command line ended as it should, else what went wrong."""
    from alts_pin.cli import main

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(argv)
    lines = err.getvalue().splitlines()
    errors = [x for x in lines if not x.startswith("alts-pin: warning:")]
    if code not in (0, 1, 2, 3):
        return f"exit code {code}"
    if code and (len(errors) != 1 or not errors[0].startswith("alts-pin: error: ")):
        return f"exit {code} with stderr {errors[:3]!r}"
    for path in out.rglob("*.json"):
        try:
            json.loads(path.read_text(), parse_constant=_no_nan)
        except ValueError as exc:
            return f"{path.name}: not valid JSON ({exc})"
    return None


def _no_nan(name: str) -> float:
    raise ValueError(f"{name} in a JSON file")


def _urdf_case(text: str, folder: Path) -> str | None:
    return hostile.urdf_bytes_case(text.encode("utf-8"), folder)


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def _case(rng: random.Random, case_dir: Path, urdf_file: Path, base: dict):
    """(family, the input as the report shows it, the check to run) of one case."""
    draw = rng.random()
    if draw < 0.2:
        what = _urdf(rng)
        return "urdf", what, lambda: _urdf_case(what, case_dir)
    if draw < 0.35:
        data = hostile.hostile_urdf(rng, case_dir)
        return (
            "hostile-urdf",
            data[:300].decode("latin-1"),
            lambda: hostile.urdf_bytes_case(data, case_dir, rng),
        )
    if draw < 0.5:
        name, kw = hostile.api_call(rng, case_dir, base)
        return "api", f"{name}({kw!r:.300})", lambda: hostile.api_case(name, kw, base)
    if draw < 0.58:
        text = hostile.json_shape(rng, base["valid"])
        return "json", text[:300], lambda: hostile.json_case(text, case_dir)
    if draw < 0.63:
        names = hostile.joint_names(rng, 3)
        return "names", names, lambda: hostile.names_case(names, base["result"], case_dir)
    line = rng.choice(SEEDS).replace("OUT", str(case_dir)).replace("URDF", str(urdf_file))
    what = _mutate(rng, line.split())
    return "cli", what, lambda: _cli_case(what, case_dir)


def run(cases: int, seed: int, seconds: float, case_seconds: int = 20) -> dict:
    """Fuzz `cases` inputs (or until `seconds` pass); returns counts and findings."""
    rng = random.Random(seed)
    signal.signal(signal.SIGALRM, _alarm)
    found, t0 = [], time.monotonic()
    done = dict.fromkeys(("cli", "urdf", "hostile-urdf", "api", "json", "names"), 0)
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)  # a relative output path lands in the case's folder, not the checkout
        urdf_file = Path(tmp) / "user.urdf"
        from alts_pin.urdfgen import planar_urdf

        urdf_file.write_text(planar_urdf(3))
        base = hostile.api_base(Path(tmp))
        base["valid"] = base["result"].to_dict()
        for k in range(cases):
            if time.monotonic() - t0 > seconds:
                break
            case_dir = Path(tmp) / f"c{k}"
            case_dir.mkdir()
            kind, what, check = _case(rng, case_dir, urdf_file, base)
            signal.alarm(case_seconds)
            try:
                problem = check()
            except _Timeout:
                problem = f"no answer within {case_seconds} s"
            except MemoryError:
                problem = "MemoryError"
            except BaseException as exc:  # a finding, whatever it is
                tb = traceback.format_exception(exc)
                problem = f"{type(exc).__name__}: {exc} at {tb[-2].strip()[:200]}"
            finally:
                signal.alarm(0)
            done[kind] += 1
            if problem:
                found.append({"kind": kind, "input": repr(what)[:400], "problem": problem})
        os.chdir(here)
    return {"cases": done, "findings": found, "seconds": round(time.monotonic() - t0, 1)}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--cases", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--memory-gb", type=float, default=4.0)
    args = p.parse_args()
    cap = int(args.memory_gb * 2**30)
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    report = run(args.cases, args.seed, args.seconds)
    print(json.dumps(report, indent=1))
    return 1 if report["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
