"""Config: every option typed, ranged and parsed in one place."""

import numpy as np
import pytest

from alts_pin.core.config import Config
from alts_pin.errors import ConfigError


def test_numpy_scalars_are_numbers_and_whole_floats_are_counts():
    c = Config(updates=np.int64(5), noise=np.float32(2.5), goal_scaling=np.bool_(False))
    assert c.updates == 5 and type(c.updates) is int
    assert c.noise == 2.5 and type(c.noise) is float and c.goal_scaling is False
    assert type(Config(updates=3.0).updates) is int


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"updates": 1.5}, "updates must be a whole number"),
        ({"updates": 10**9}, r"updates must be in \[1, 100000\], got 1000000000"),
        ({"rollouts": 5000}, r"rollouts must be in \[1, 1000\]"),
        ({"noise": 1e300}, r"noise must be in \[0, 1e\+06\]"),
        ({"eliteness": 1e308}, r"eliteness must be in \(0, 1000\]"),
        ({"ridge": 1e308}, r"ridge must be in \[0, 1000\]"),
        ({"alpha_x": 1e300}, r"alpha_x must be in \(0, 10000\]"),
        ({"tau_x": -1.0}, r"tau_x must be in \(0, 10000\]"),
        ({"anneal": 0.0}, r"anneal must be in \(0, 1\]"),
        ({"rho": 0.3}, r"rho must be in \[0.4762, 1\]"),
        ({"noise": float("nan")}, "noise must be finite"),
        ({"noise": "5"}, "noise must be a number"),
        ({"goal_scaling": 1}, "goal_scaling must be true or false"),
        ({"reuse": 10}, r"reuse \(10\) must be smaller than rollouts \(10\)"),
    ],
)
def test_out_of_range_options_name_the_option_and_the_range(options, message):
    with pytest.raises(ConfigError, match=message):
        Config(**options)


def test_parse_and_canonical():
    assert Config.parse("updates", " 12 ") == 12 and Config.parse("tau", "none") is None
    assert Config.parse("goal_scaling", "off") is False and Config.parse("noise", "1e1") == 10.0
    assert Config.canonical("noise", 5) == 5.0 and type(Config.canonical("updates", 5)) is int
    for name, text, message in [
        ("noise", "abc", "noise: expected a number"),
        ("goal_scaling", "maybe", "expected true or false"),
        ("anneel", "1", "did you mean 'anneal'"),
    ]:
        with pytest.raises(ConfigError, match=message):
            Config.parse(name, text)
