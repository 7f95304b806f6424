"""The standalone page's verdict box: the plan's verdict and warnings, under the caption (the
top right corner is meshcat's controls)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..result.verdict import html

if TYPE_CHECKING:
    from ..result import Result

_STYLE = (
    "position: absolute; left: 8px; top: 32px; max-width: 45vw; max-height: 40vh; "
    "overflow: auto; font: 13px sans-serif; color: #222; background: rgba(255, 255, 255, 0.85); "
    "border-radius: 3px"
)


def box(result: Result) -> str:
    """The verdict box of `result`'s page (`result.verdict.html`, placed over the scene)."""
    return f'<div id="alts-pin-verdict" style="{_STYLE}">{html(result)}</div>'
