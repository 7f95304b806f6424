"""cProfile of one UR5 paper-task plan: where a method's planning time goes.

    .venv/bin/python benchmarks/profile_plan.py ilwr-pi2 [--top 15]
    .venv/bin/python -X importtime -c "import alts_pin" 2>&1 | sort -t'|' -k2 -n | tail

docs/performance.md summarizes both for the methods it names.
"""

import argparse
import cProfile
import pstats
import sys

import ours


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("method", help="a key of alts_pin.planner.METHODS")
    ap.add_argument("--top", type=int, default=15, help="rows per listing (default 15)")
    ap.add_argument("--updates", type=int, help="PI² updates (default: the planner's)")
    args = ap.parse_args(argv)
    from alts_pin import plan

    task = ours.ur5_task()
    options = {} if args.updates is None else {"updates": args.updates}
    plan(task, args.method, seed=0, updates=2)  # warm-up: lazy imports stay out of the profile
    prof = cProfile.Profile()
    prof.enable()
    res = plan(task, args.method, seed=0, **options)
    prof.disable()
    print(f"{args.method}: plan_s {res.timing['plan_s']:.3f} s (under the profiler)")
    stats = pstats.Stats(prof).strip_dirs()
    stats.sort_stats("cumulative").print_stats(args.top)
    stats.sort_stats("tottime").print_stats(args.top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
