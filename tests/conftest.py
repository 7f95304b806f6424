"""Fixtures shared by the whole suite."""

import pytest
from matplotlib.image import imread


def _not_blank(path) -> None:
    img = imread(path)[..., :3]
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert img.var() > 1e-3, f"{path} looks blank"
    ink = (img.min(axis=-1) < 0.9).mean()  # share of pixels that are not (nearly) white
    assert ink > 0.02, f"{path}: only {ink:.1%} drawn"


@pytest.fixture
def not_blank():
    """Check that a PNG is a real figure: large enough, varied, with > 2 % of its pixels drawn."""
    return _not_blank
