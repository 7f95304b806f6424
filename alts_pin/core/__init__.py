"""The learning core: pure numpy on joint-space arrays (no robot, no file, no screen).

Notation (the paper's): `s` phase, `h` gating, `B` basis rows, `w` weights (2Γ per joint for
iLWR, Γ for LWR), `K` rollouts, `N` time steps, `D` joints. Arrays are laid out with time last:
trajectories are (..., D, N+1), basis rows (D, N+1, P).
"""
