"""Speed of alts_pin on this machine beside its peers, printed as one set of tables.

    make bench                                   # = .venv/bin/python benchmarks/run.py
    .venv/bin/python benchmarks/run.py --quick --no-peers     # smoke run, seconds
    .venv/bin/python benchmarks/run.py --reproduce-quick      # + `make reproduce-quick` (minutes)

Sections: 1. µs per rollout (ours, movement_primitives, pydmps); 2. a whole PI² update per
method, amortized; 3. the CLI's wall time by phase; 4. scaling exponents of one update in N,
K, D; 5. `make reproduce-quick`. Every figure is the median of interleaved rounds with its
min–max; nothing here is asserted anywhere (tests/test_bench.py checks only that it runs).
The peers run in benchmarks/.venv-peers (see peers.py), never in this process.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cli_wall  # sibling modules: run.py is run as a script, benchmarks/ is on sys.path
import ours
import peers
from machine import machine, print_machine
from threadpoolctl import threadpool_limits
from timer import Stat, interleaved, num, slope, table

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = {
    "full": {
        "repeats": 5,
        "target_s": 0.05,
        "update_us": (100, 500),
        "cli_repeats": 5,
        "cli_extra": [],
        "scaling": {"N": (250, 500, 1000, 2000), "K": (10, 50, 200, 1000), "D": (3, 8, 20, 50)},
        "scaling_us": (2, 12),
    },
    "quick": {
        "repeats": 2,
        "target_s": 0.005,
        "update_us": (3, 8),
        "cli_repeats": 1,
        "cli_extra": ["--updates", "5"],
        "scaling": {"N": (100, 200), "K": (4, 8), "D": (2, 4)},
        "scaling_us": (1, 3),
    },
}
CLI_METHODS = ("ilwr-pi2", "alts", "ilwr-exact")  # those of them that are in METHODS


# --- 1. rollouts ---------------------------------------------------------------------------------
def section_rollouts(s: dict, with_peers: bool) -> dict:
    """µs per rollout of ours at K = 1, 10, 100 and of the peers, interleaved rounds."""
    ks = (1, 10, 100)
    cases = ours.rollout_cases(ks)
    status = peers.ensure() if with_peers else {p: "skipped (--no-peers)" for p in peers.PEER_OF}
    peer_rounds: list[dict] = []

    def peer_round(_r: int) -> None:
        if any(v is None for v in status.values()):
            peer_rounds.append(peers.round_(s["target_s"]))

    with threadpool_limits(1):
        named = {f"{kind}/{k}": fn for (kind, k), fn in cases.items()}
        samples = interleaved(named, s["repeats"], s["target_s"], peer_round)
    out = {"ours": {}, "peers": {}, "versions": {}}
    for (kind, k), _fn in cases.items():
        out["ours"][f"{kind}/{k}"] = Stat.of([t / k * 1e6 for t in samples[f"{kind}/{k}"]])
    for key, peer in peers.PEER_OF.items():
        why = status.get(peer, "skipped (--no-peers)")
        got = [r["cases"][key] for r in peer_rounds if "cases" in r]
        errors = [r.get("error") for r in peer_rounds if "error" in r]
        errors += [g["error"] for g in got if "error" in g]
        ok = [g for g in got if "s" in g]
        if ok:
            out["peers"][key] = {"stat": Stat.of([g["s"] * 1e6 for g in ok]), "info": ok[0]}
        else:
            out["peers"][key] = {"error": why or (errors[0] if errors else "no result")}
    for r in peer_rounds:
        out["versions"].update(r.get("versions", {}))
    return out


def print_rollouts(res: dict) -> None:
    ref_key = "weights/1"
    ref = res["ours"][ref_key].median
    rows = []
    for key, stat in res["ours"].items():
        kind, k = key.split("/")
        ratio = f"{stat.median / ref:.2f}×"
        rows.append([ours.ROLLOUT_KINDS[kind], k, stat.text(), ratio, ""])
    for key, entry in res["peers"].items():
        label = peers.LABELS[key]
        if "error" in entry:
            rows.append([label, "1", "n/a", "", entry["error"]])
            continue
        stat, info = entry["stat"], entry["info"]
        note = f"{info['steps']} steps" + (
            f", step_function {info['step_function']}" if "step_function" in info else ""
        )
        rows.append([label, "1", stat.text(), f"{stat.median / ref:.2f}×", note])
    print("\n1. µs per rollout: 6 DOF, 500 steps (T = 5 s, dt = 0.01), 10 kernels per DOF")
    print(f"   ratio = median / ours weights -> trajectory at K = 1 ({num(ref)} µs)")
    heads = ["case", "K", "µs/rollout median [min–max]", "ratio", "note"]
    print(table(heads, rows))
    if res["versions"]:
        print("   peers: " + ", ".join(f"{k} {v}" for k, v in res["versions"].items()))


# --- 2. the amortized update ---------------------------------------------------------------------
def section_updates(s: dict) -> dict:
    task = ours.ur5_task()
    # the exact methods spend no rollout: no PI² update to time
    return ours.update_rounds(task, ours.methods("pi2"), s["update_us"], s["repeats"])


def print_updates(res: dict, s: dict, eval_us: float) -> None:
    u1, u2 = s["update_us"]
    base = res.get("ilwr-pi2") or next(iter(res.values()))
    base_us = Stat.of(base["us_rollout"]).median
    rows = []
    for m, r in res.items():
        t1 = Stat.of([x["s"] for x in r["runs"][u1]])
        t2 = Stat.of([x["s"] for x in r["runs"][u2]])
        per = Stat.of(r["us_rollout"])
        ev = f"{r['runs'][u1][0]['events']}/{r['runs'][u2][0]['events']}"
        rows.append(
            [
                m,
                t1.text(),
                t2.text(),
                Stat.of(r["ms_update"]).text(),
                per.text(),
                f"{per.median / base_us:.2f}×",
                f"{per.median / eval_us:.1f}×",
                ev,
            ]
        )
    print("\n2. A whole PI² update, amortized: alts_pin.plan(UR5 paper task, m, updates=U),")
    print(f"   U = {u1} and {u2}; per update = (t{u2} − t{u1}) / {u2 - u1}; per rollout = the same")
    print("   / the noisy rollouts between them (K − reuse = 5 per update by default)")
    heads = [
        "method",
        f"plan s, U={u1}",
        f"plan s, U={u2}",
        "ms/update",
        "µs/rollout",
        "÷ ilwr-pi2",
        "÷ evaluate K=10",
        "basis events",
    ]
    print(table(heads, rows))


# --- 3. the CLI ----------------------------------------------------------------------------------
def section_cli(s: dict) -> dict:
    names = [m for m in CLI_METHODS if m in ours.methods()]
    walls = cli_wall.rounds(names, s["cli_repeats"], s["cli_extra"])
    return {"methods": names, "walls": walls, "commands": cli_wall.commands(names, s["cli_extra"])}


def cli_phases(res: dict) -> dict[str, dict[str, Stat]]:
    """Per method: each phase's Stat (s), from per-round differences."""
    w = res["walls"]
    help_, task = w["help"], w["task"]
    out = {}
    for m in res["methods"]:
        total, plan_s = w[f"plan {m}"], w[f"plan_s {m}"]
        rest = [t - h - k - p for t, h, k, p in zip(total, help_, task, plan_s, strict=True)]
        out[m] = {
            'python -c "import numpy, pinocchio"': Stat.of(w["numpy+pinocchio"]),
            'python -c "import alts_pin"': Stat.of(w["import alts_pin"]),
            "start-up: alts-pin --help": Stat.of(help_),
            "task/IK: robot + paper task, timed inside": Stat.of(task),
            "planning: timing.plan_s": Stat.of(plan_s),
            "output: total − the three above": Stat.of(rest),
            "total wall": Stat.of(total),
        }
    return out


def print_cli(res: dict) -> None:
    phases = cli_phases(res)
    names = res["methods"]
    rows = []
    for i, phase in enumerate(next(iter(phases.values()))):
        cells = [phase]
        for m in names:
            st, total = phases[m][phase], phases[m]["total wall"].median
            share = f"{st.median / total:4.0%}" if i >= 2 else "    "  # 2 context rows
            cells.append(f"{st.text()}  {share}")
        rows.append(cells)
    print("\n3. Wall time of `alts-pin plan --urdf ur5 --via 1.5`, s, and share of the total")
    print(table(["phase", *(f"--method {m}" for m in names)], rows))


# --- 4. scaling ----------------------------------------------------------------------------------
def section_scaling(s: dict) -> dict:
    return ours.scaling_rounds(s["scaling"], s["scaling_us"], s["repeats"])


def print_scaling(res: dict, s: dict) -> None:
    rows = []
    for axis, by_size in res.items():
        sizes = list(by_size)
        med = [Stat.of(v).median for v in by_size.values()]
        per_round = [slope(sizes, list(ts)) for ts in zip(*by_size.values(), strict=True)]
        rounds = Stat.of(per_round)
        times = "  ".join(f"{n}: {t * 1e3:.3g}" for n, t in zip(sizes, med, strict=True))
        rows.append([axis, times, f"{slope(sizes, med):.2f}", f"{rounds.lo:.2f}–{rounds.hi:.2f}"])
    u1, u2 = s["scaling_us"]
    print("\n4. Scaling of one update: core.alts.learn (iLWR-PI²-DP, no basis learning) on a")
    print(f"   synthetic one-via problem, ({u2} − {u1} updates) / {u2 - u1}; the other sizes at")
    print(f"   N = {ours.BASE['N']}, K = {ours.BASE['K']}, D = {ours.BASE['D']} (reuse K/2)")
    heads = ["size", "ms per update at each size (medians)", "exponent", "per-round"]
    print(table(heads, rows))


def scaling_exponents(res: dict) -> dict[str, float]:
    return {a: slope(list(b), [Stat.of(v).median for v in b.values()]) for a, b in res.items()}


# --- 5. reproduce-quick --------------------------------------------------------------------------
def section_reproduce(run: bool) -> dict:
    cmd = ["make", "reproduce-quick"]
    if not run:
        return {"skipped": "skipped (pass --reproduce-quick)", "command": " ".join(cmd)}
    with tempfile.TemporaryDirectory() as tmp:  # results to a scratch folder, not docs/results
        cmd.append(f"RESULTS={tmp}")
        t0 = time.perf_counter()
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or ["?"])[-1]
        return {"error": f"exit code {p.returncode}: {tail}", "command": " ".join(cmd)}
    return {"s": wall, "command": " ".join(cmd)}


def print_reproduce(res: dict) -> None:
    print("\n5. `make reproduce-quick` wall time")
    if "s" in res:
        print(f"   {res['s']:.0f} s ({res['s'] / 60:.1f} min): {res['command']}")
    else:
        print(f"   {res.get('skipped') or res.get('error')}")


# --- main ----------------------------------------------------------------------------------------
def print_commands(cli: dict, s: dict, with_peers: bool) -> None:
    print("\ncommands:")
    print("  make bench  =  .venv/bin/python benchmarks/run.py  (see its --help)")
    print("  1. in process: dmp.integrate(x0, g, f), core.alts.evaluate(dmp, space, problem, phi)")
    if with_peers:
        print(f"     peers: {peers.command(s['target_s'])}")
    print("  2. in process: alts_pin.plan(paper_task('ur5', via=1.5), m, seed=0, updates=U)")
    for key, cmd in cli["commands"].items():
        shown = cli_wall.shown(cmd).replace("<tmp>.json", "$TMP/result.json")
        print(f"  3. {key}: {shown}")
    print("  4. in process: core.alts.learn(dmp, problem, basis, w, Config(...), rng, dual=True)")


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: tiny sizes, few repeats")
    ap.add_argument("--no-peers", action="store_true", help="skip movement_primitives, pydmps")
    ap.add_argument("--reproduce-quick", action="store_true", help="time make reproduce-quick")
    ap.add_argument("--repeats", type=int, help="interleaved rounds (default 5; --quick 2)")
    ap.add_argument("--json", metavar="PATH", help="also write every figure as JSON")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    s = dict(SETTINGS["quick" if args.quick else "full"])
    if args.repeats:
        s["repeats"] = s["cli_repeats"] = args.repeats
    t0 = time.perf_counter()
    m = machine()
    print_machine(m)
    print(f"repeats: {s['repeats']} interleaved rounds (CLI: {s['cli_repeats']}); median [min–max]")
    rollouts = section_rollouts(s, not args.no_peers)
    print_rollouts(rollouts)
    updates = section_updates(s)
    print_updates(updates, s, rollouts["ours"]["evaluate/10"].median)
    cli = section_cli(s)
    print_cli(cli)
    scaling = section_scaling(s)
    print_scaling(scaling, s)
    reproduce = section_reproduce(args.reproduce_quick)
    print_reproduce(reproduce)
    print_commands(cli, s, not args.no_peers)
    m["load_end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    m["wall_s"] = time.perf_counter() - t0
    print(f"\nload average {m['load_end']} (end); benchmark wall {m['wall_s']:.0f} s")
    if args.json:
        write_json(args.json, m, rollouts, updates, cli, scaling, reproduce)
    return 0


def write_json(path, m, rollouts, updates, cli, scaling, reproduce) -> None:
    """Every figure (medians and ranges) as JSON, for the smoke test and for later comparison."""

    def stat(v):
        return v.to_dict() if isinstance(v, Stat) else v

    data = {
        "machine": m,
        "rollouts_us": {k: stat(v) for k, v in rollouts["ours"].items()},
        "peers_us": {
            k: stat(v["stat"]) if "stat" in v else {"error": v["error"]}
            for k, v in rollouts["peers"].items()
        },
        "update": {
            meth: {
                "ms_update": Stat.of(r["ms_update"]).to_dict(),
                "us_rollout": Stat.of(r["us_rollout"]).to_dict(),
            }
            for meth, r in updates.items()
        },
        "cli_s": {
            meth: {ph: st.to_dict() for ph, st in phases.items()}
            for meth, phases in cli_phases(cli).items()
        },
        "scaling_exponent": scaling_exponents(scaling),
        "reproduce_quick": reproduce,
    }
    Path(path).write_text(json.dumps(data, indent=1, ensure_ascii=False))


if __name__ == "__main__":
    sys.exit(main())
