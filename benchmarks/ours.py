"""Our side of the benchmarks, timed in this process: batched rollouts, the amortized PI²
update of each method on the UR5 paper task, and the scaling of one update in N, K and D.

Every call into alts_pin is here, in a few small builders, so a refactor of the package
changes this file only.
"""

import time

import numpy as np
from threadpoolctl import threadpool_limits

from alts_pin.core import cost as cost_mod
from alts_pin.core import pi2
from alts_pin.core.alts import Problem, Space, evaluate, learn
from alts_pin.core.config import Config
from alts_pin.core.dmp import DMP, demo_derivatives, fit_weights, minimum_jerk, target_forcing

DURATION, N_BASIS = 5.0, 10


def synthetic(n_steps: int, n_joints: int, seed: int = 0):
    """A one-via joint-space problem like the paper's (T = 5 s, Γ = 10, via at 1.5 s) on the
    planner's DMP (τ = T, τ_x = T / 4): (dmp, problem, basis, LfD weights of a min-jerk)."""
    dmp = DMP("ilwr", DURATION, DURATION / n_steps, tau=DURATION, tau_x=DURATION / 4)
    rng = np.random.default_rng(seed)
    x0, g = rng.uniform(-1, 1, n_joints), rng.uniform(-1, 1, n_joints)
    via = np.array([round(0.3 * n_steps)])
    targets = cost_mod.Targets(g, via, rng.uniform(-1, 1, (1, n_joints)))
    problem = Problem(x0, targets, g - x0)
    basis = dmp.initial_basis(n_joints, N_BASIS)
    q = minimum_jerk(x0, g, dmp.t, DURATION)
    f = target_forcing(dmp, q, *demo_derivatives(q, dmp.dt), g)
    w = fit_weights(dmp.rows(basis), f, problem.scale, 1e-8)
    return dmp, problem, basis, w


def loop_integrate(dmp: DMP, x0: np.ndarray, g: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Semi-implicit Euler as a Python loop over time, vectorized over K × D (the prototype's
    design, kept as the reference the batched integrator replaced)."""
    q = np.empty_like(f)
    x, v = np.broadcast_to(x0, f.shape[:-1]).astype(float), np.zeros(f.shape[:-1])
    q[..., 0] = x
    k, c, dt = dmp.stiffness, dmp.damping, dmp.dt
    for i in range(f.shape[-1] - 1):
        v = v + dt * (-k * (x - g) - c * v + f[..., i] / dmp.tau_x**2)
        x = x + dt * v
        q[..., i + 1] = x
    return q


ROLLOUT_KINDS = {
    "integrate": "ours DMP.integrate (blocked impulse response), forcing given",
    "weights": "ours weights -> trajectory (G·w, integrate)",
    "evaluate": "ours core.alts.evaluate (integrate + eq. 31 cost)",
    "response": "ours the learner's rollouts (linear response + eq. 31)",
    "loop": "ours numpy time loop over K×D (old prototype)",
}


def rollout_cases(ks: tuple[int, ...], n_steps: int = 500, n_joints: int = 6) -> dict:
    """Callables for each (kind, K): one call integrates K rollouts. Key: (kind, K)."""
    dmp, problem, basis, w = synthetic(n_steps, n_joints)
    space = Space.of(dmp, basis, dual=True)
    rng = np.random.default_rng(1)
    x0, g, scale = problem.x0, problem.goal, problem.scale
    resp, gw, x, eps_of = _learner(dmp, space, problem, w)
    cases = {}
    for k in ks:
        W = w[None] + rng.normal(0.0, 0.1, (k, *w.shape))  # K perturbed weight sets
        phi = np.einsum("dtp,kdp->kdt", space.rows, W)
        f = dmp.forcing(phi, scale)

        def weights(W=W):
            dmp.integrate(x0, g, dmp.forcing(np.einsum("dtp,kdp->kdt", space.rows, W), scale))

        cases["integrate", k] = lambda f=f: dmp.integrate(x0, g, f)
        cases["weights", k] = weights
        cases["evaluate", k] = lambda phi=phi: evaluate(dmp, space, problem, phi)
        eps = eps_of(k)
        cases["response", k] = lambda eps=eps: _noisy(space, resp, gw, x, eps)
        cases["loop", k] = lambda f=f: loop_integrate(dmp, x0, g, f)
    return cases


def _learner(dmp, space, problem, w):
    """What `core.alts.learn` holds per basis: its `Response`, the policy's φ and columns, and
    a sampler of ε for a batch of K."""
    from alts_pin.core.response import Response

    resp = Response.of(dmp, space, problem, dmp.transient())
    gw, x, _ = resp.policy(space, w)
    sigma = pi2.sigma_for(resp.rms, 10.0)
    rng = np.random.default_rng(2)
    return resp, gw, x, lambda k: pi2.sample(rng, k, sigma, space.n_explore)


def _noisy(space, resp, gw, x, eps):
    """K noisy rollouts as the learner makes and prices them: φ = G w + δφ, eq. (31) per step."""
    phi = gw[None] + pi2.perturbation(space.rows, eps, explore_t=space.explore_t)
    return resp.noisy(phi, x, eps)


# --- the amortized PI² update on the UR5 paper task -------------------------------------------
def ur5_task():
    """The paper's UR5 one-via task (via at 1.5 s), wherever the package keeps the preset."""
    import alts_pin

    paper_task = getattr(alts_pin, "paper_task", None)
    if paper_task is None:  # the paper presets moved to alts_pin.paper
        from alts_pin.paper.presets import paper_task
    return paper_task(alts_pin.load_robot("ur5"), via=(1.5,))


def methods(solver: str | None = None) -> list[str]:
    """The planner's methods; with `solver`, those that find w that way ("pi2": by rollouts)."""
    from alts_pin.planner import METHODS

    return [m for m, x in METHODS.items() if solver in (None, getattr(x, "solver", "pi2"))]


def plan_once(task, method: str, updates: int) -> dict:
    """One `alts_pin.plan` (seed 0): its planning seconds, rollouts and basis events."""
    from alts_pin import plan

    res = plan(task, method, seed=0, updates=updates)
    return {"s": res.timing["plan_s"], "rollouts": res.rollouts, "events": len(res.bases)}


def update_rounds(task, method_names, us: tuple[int, int], repeats: int) -> dict:
    """Interleaved rounds of plan(task, m, updates=U) for both U: per method, the samples of
    ms per update and µs per rollout from the difference of the two plans of each round."""
    u1, u2 = us
    plan_once(task, method_names[0], u1)  # warm-up: lazy imports, robot caches
    out = {m: {"ms_update": [], "us_rollout": [], "runs": {u1: [], u2: []}} for m in method_names}
    for _ in range(repeats):
        for m in method_names:
            a, b = plan_once(task, m, u1), plan_once(task, m, u2)
            out[m]["runs"][u1].append(a)
            out[m]["runs"][u2].append(b)
            out[m]["ms_update"].append((b["s"] - a["s"]) / (u2 - u1) * 1e3)
            out[m]["us_rollout"].append((b["s"] - a["s"]) / (b["rollouts"] - a["rollouts"]) * 1e6)
    return out


# --- scaling of one update in N, K, D ----------------------------------------------------------
BASE = {"N": 500, "K": 10, "D": 6}


def learn_seconds(n_steps: int, k: int, n_joints: int, updates: int) -> float:
    """Wall seconds of core.alts.learn (iLWR-PI²-DP, no basis learning) on a synthetic problem."""
    dmp, problem, basis, w = synthetic(n_steps, n_joints)
    config = Config(updates=updates, rollouts=k, reuse=k // 2, elites=min(5, k))
    rng = np.random.default_rng(0)
    with threadpool_limits(1):
        t0 = time.perf_counter()
        learn(dmp, problem, basis, w, config, rng, dual=True, basis_learning="none")
        return time.perf_counter() - t0


def scaling_rounds(sizes: dict[str, tuple[int, ...]], us: tuple[int, int], repeats: int) -> dict:
    """Seconds per update at each size of each axis (others at BASE), from the difference of
    `us` updates, in interleaved rounds: {axis: {size: [samples]}}."""
    u1, u2 = us
    learn_seconds(100, 4, 2, 1)  # warm-up
    out = {axis: {s: [] for s in values} for axis, values in sizes.items()}
    for _ in range(repeats):
        for axis, values in sizes.items():
            for s in values:
                dims = dict(BASE, **{axis: s})
                args = (dims["N"], dims["K"], dims["D"])
                t = learn_seconds(*args, u2) - learn_seconds(*args, u1)
                # floor: a tiny smoke-run size can measure ≤ 0 under load; log() needs > 0
                out[axis][s].append(max(t, 1e-9) / (u2 - u1))
    return out
