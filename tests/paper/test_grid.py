"""What a sweep runs: via times from text, and a grid that checks its settings."""

import json

import pytest

from alts_pin.errors import AltsPinError
from alts_pin.paper.grid import Run, SweepError, make_grid, parse_times
from alts_pin.planner import METHODS


def test_parse_times():
    times = parse_times("1.25:1.95:0.05")
    assert len(times) == 15 and times[0] == 1.25 and times[-1] == 1.95 and 1.4 in times
    assert parse_times("1.5, 1.25") == (1.25, 1.5)
    for bad in ("1.25:1.95", "a,b", "2:1:0.1", ""):
        with pytest.raises(SweepError):
            parse_times(bad)


def test_grid_checks_its_settings():
    with pytest.raises(SweepError, match="two-via"):
        make_grid("ur5", task="two-via")
    with pytest.raises(SweepError, match="unknown"):
        make_grid("scara", methods=["alts", "pi2"])
    with pytest.raises(AltsPinError, match="updates"):
        make_grid("scara", options={"updates": 0})
    with pytest.raises(AltsPinError, match="inside"):
        make_grid("scara", via_times=(6.0,))
    quick = make_grid("planar10", quick=True)
    assert len(quick.runs()) == 3 * 3 * len(METHODS) and dict(quick.options)["updates"] == 400
    # the key holds every option, defaults included, and 10 and 10.0 are one setting
    plain = make_grid("scara", seeds=1).runs()[0]
    assert make_grid("scara", seeds=1, options={"noise": 15}).runs()[0].key == plain.key
    assert json.loads(plain.key)["options"]["noise"] == 15.0
    assert make_grid("scara", seeds=1, options={"noise": 5}).runs()[0].key != plain.key
    # the paper profile: the options added since its protocol are left out at their legacy values
    # (its records keep their keys); the exact methods are not repeated there
    paper = make_grid("scara", seeds=1, profile="paper")
    assert paper.methods == ("lwr-pi2", "ilwr-pi2", "ilwr-pi2-restart", "alts")
    keyed = json.loads(paper.runs()[0].key)["options"]
    assert "learner" not in keyed and "race" not in keyed and keyed["anneal"] == 0.01
    assert paper.runs()[0].config_options["learner"] == "pi2" and paper.config.learner == "pi2"
    assert json.loads(plain.key)["options"]["learner"] == "pibb"
    with pytest.raises(SweepError, match="unknown profile"):
        make_grid("scara", profile="nope")
    with pytest.raises(SweepError, match="profile=NAME"):
        make_grid("scara", options={"profile": "paper"})
    gam = make_grid("scara", task="two-via", seeds=2, basis_counts=[10, 4])
    assert gam.cases == ((1.15, 1.6),) and gam.basis_counts == (4, 10)
    assert {r.basis for r in gam.runs()} == {4, 10} and len(gam.runs()) == 2 * (
        2 * len(METHODS) - 1
    )  # no LWR at Γ = 4


def test_a_run_is_its_settings():
    run = make_grid("scara", task="two-via", seeds=1).runs()[0]
    again = Run.from_settings(json.loads(run.key))
    assert again == run and again.key == run.key and again.slug == run.slug


def test_a_basis_too_small_for_the_exact_constraints_has_no_run():
    from alts_pin.paper.grid import make_grid

    grid = make_grid("scara", "two-via", seeds=1, basis_counts=(4, 5), quick=True)
    cells = {(r.method, r.basis) for r in grid.runs()}
    # LWR's Γ = 4 weights per joint cannot meet 2 vias + an end at rest (4 constraints)
    assert ("lwr-pi2", 4) not in cells and ("lwr-pi2", 5) in cells and ("ilwr-pi2", 4) in cells
    assert {(r.method, r.basis) for r in grid.representatives()} >= {("lwr-pi2", 5)}
    soft = make_grid("scara", "two-via", seeds=1, basis_counts=(4,), quick=True, profile="eq31")
    assert ("lwr-pi2", 4) in {(r.method, r.basis) for r in soft.runs()}  # soft vias: no limit
