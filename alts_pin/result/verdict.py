"""A result's verdict in words: whether it passed (`passed`), one line (`summary`) and the same
with every warning as HTML (`html`), for the command line, the notebook and the page alike."""

from __future__ import annotations

import html as html_mod
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .record import Result

__all__ = ["html", "passed", "summary"]

#: Exceeded limits named in the one-line summary; the warnings list every one.
_SHOWN = 3
_COLOURS = {True: "#1a7f37", False: "#c62828", None: "#666666"}


def passed(result: Result) -> bool | None:
    """True when the plan held every limit, every moving joint's speed was checked and every via
    passed; None when the result holds no verdict (written before plans were checked).

    `Result.ok`, and also False for a joint moving without a known velocity limit in files
    written before such a joint made a plan not ok."""
    if result.ok is None:
        return None
    joints = result.limits.joints if result.limits is not None else ()
    return bool(result.ok) and not any(j.unverified for j in joints)


def summary(result: Result) -> str:
    """The verdict in one line: ok and what was checked, or NOT OK and why."""
    state = passed(result)
    if state is None:
        return "not checked (this result was written before plans were checked)"
    joints = result.limits.joints if result.limits is not None else ()
    if state:
        accel = any(j.acceleration_limit is not None for j in joints)
        kinds = "position, velocity and acceleration" if accel else "position and velocity"
        unchecked = "" if accel else "; accelerations not checked (no limit given)"
        within = f"{_count(len(joints), 'joint')} within {kinds} limits"
        return f"ok: {within}, every via passed{_clear(result)}{unchecked}"
    reasons = []
    exceeded = [(j, kind) for j in joints for kind in j.exceeded]
    if exceeded:
        shown = ", ".join(f"{j.joint} {k} {j.ratio_of(k):.2f}x" for j, k in exceeded[:_SHOWN])
        more = f" and {len(exceeded) - _SHOWN} more" if len(exceeded) > _SHOWN else ""
        reasons.append(f"{_count(len(exceeded), 'limit')} exceeded ({shown}{more})")
    unverified = [j.joint for j in joints if j.unverified]
    if unverified:
        reasons.append(
            f"{_count(len(unverified), 'joint')} unverified, no velocity limit known "
            f"({', '.join(unverified)})"
        )
    spans = result.collisions.collisions if result.collisions is not None else ()
    if spans:
        deep = min(spans, key=lambda s: s.deepest.distance).deepest
        how = f"{deep.depth_mm:.0f} mm deep" if deep.distance < 0 else "in contact"
        reasons.append(
            f"{_count(len(spans), 'collision')} (deepest: {deep.pair.label} at t = {deep.t:.2f} "
            f"s, {how})"
        )
    return "NOT OK: " + ("; ".join(reasons) or "a via point was missed")


def _clear(result: Result) -> str:
    """How the collision check passed: the closest approach, or why nothing was checked."""
    report = result.collisions
    if report is None:
        return ""
    if not report.verified:
        return f"; collisions not checked ({report.note})"
    c = report.closest
    if c is None:
        return ", no collision (no pair to check)"
    return f", no collision (closest {1e3 * c.distance:.1f} mm: {c.pair.label} at {c.t:.2f} s)"


def html(result: Result) -> str:
    """The summary and every warning of the result, as an HTML block (text escaped)."""
    colour = _COLOURS[passed(result)]
    items = "".join(f"<li>{html_mod.escape(w)}</li>" for w in result.warnings)
    listed = f'<ul style="margin: 2px 0; padding-left: 18px">{items}</ul>' if items else ""
    return (
        f'<div class="alts-pin-verdict" style="border-left: 4px solid {colour}; '
        f'padding: 2px 8px"><b style="color: {colour}">verdict: '
        f"{html_mod.escape(summary(result))}</b>{listed}</div>"
    )


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'s' * (n != 1)}"
