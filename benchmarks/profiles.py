"""Wall time of a plan under the default profile against the paper's, per robot and method.

    .venv/bin/python benchmarks/profiles.py            # 3 robots × 4 learning methods, 5 rounds
    .venv/bin/python benchmarks/profiles.py --rounds 2 --robots scara

Each round plans every (robot, method) once with each profile, one after the other, so the two
see the same machine; the table shows the medians of `plan_s` over the rounds and their ratio
(issue 11 asks for at most 1.2). Seeds 0, 1, 2, … one per round. Nothing here is asserted.
"""

import argparse
import statistics

from threadpoolctl import threadpool_limits

import alts_pin as ap
from alts_pin.planner import LEARNING


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--robots", default="scara,planar10,ur5")
    a = p.parse_args()
    methods = LEARNING
    tasks = {r: ap.paper_task(r, via=1.5) for r in a.robots.split(",")}
    times: dict = {}
    with threadpool_limits(1):
        for task in tasks.values():  # warm-up: imports and first-call caches
            ap.plan(task, "ilwr-pi2", updates=5)
        for seed in range(a.rounds):
            for r, task in tasks.items():
                for m in methods:
                    for profile in ("paper", "default"):
                        res = ap.plan(task, m, seed=seed, profile=profile)
                        times.setdefault((r, m, profile), []).append(res.timing["plan_s"])
    print("| robot | method | paper plan_s | default plan_s | default / paper |")
    print("|---|---|---|---|---|")
    ratios = []
    for r in tasks:
        for m in methods:
            old = statistics.median(times[(r, m, "paper")])
            new = statistics.median(times[(r, m, "default")])
            ratios.append(new / old)
            print(f"| {r} | {m} | {old:.3f} | {new:.3f} | {new / old:.2f} |")
    print(f"\nlargest ratio {max(ratios):.2f}, median {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
