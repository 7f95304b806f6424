"""Typed results: attributes, reprs, sampling, exports, JSON round trip, damaged files refused."""

import json

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.result import Cost, Errors, HistoryEntry, Optimality, Result


@pytest.fixture(scope="module")
def result() -> Result:
    return ap.plan(
        ap.paper_task("scara", via=1.5), "alts", seed=0, updates=40, stall=1.0, patience=1
    )


def test_parts_are_typed_and_read_by_attribute_only(result):
    assert isinstance(result.cost, Cost) and isinstance(result.errors, Errors)
    assert all(isinstance(h, HistoryEntry) for h in result.history)
    assert result.cost.total > 0 and result.cost.to_dict()["total"] == result.cost.total
    assert result.errors.to_dict()["vias"][0]["joint_rad"] == result.errors.vias[0].joint_rad
    assert result.history[-1].rollouts == result.rollouts == 10 + 39 * 5
    assert result.bases, "stall=1, patience=1 must try a basis"
    assert np.asarray(result.basis.centers).shape == (3, 10)
    # one way to read a result: the dict-style reads say what to write instead
    with pytest.raises(TypeError, match=r"Cost is read by attribute \(cost.total for \['total'\]"):
        result.cost["total"]
    with pytest.raises(TypeError, match="read by attribute"):
        "total" in result.cost  # noqa: B015


def test_json_round_trip_keeps_every_value_and_the_layout(result, tmp_path):
    path = result.to_json(tmp_path / "r.json")
    raw = json.loads(path.read_text())
    assert list(raw) == [
        "robot", "frame", "joint_names", "method", "seed", "config", "dt", "duration", "t", "q",
        "qd", "qdd", "start", "goal", "vias", "ee_path", "cost", "errors", "history", "basis",
        "bases", "demo", "q_initial", "rollouts", "timing", "versions", "urdf", "warnings",
        "optimality", "limits", "ok", "urdf_sha256", "best_update", "joint_space", "task",
        "collisions",
    ]  # fmt: skip
    assert isinstance(raw["ok"], bool) and raw["limits"]["joints"][0]["joint"] == "q1"
    assert list(raw["cost"]) == ["total", "terms", "initial"]
    assert list(raw["optimality"]) == [
        "optimum", "basis_term", "bound", "optimizer_gap", "basis_gap", "via_error", "seconds",
        "acceleration", "smooth_bound", "smoothness", "kind", "gradient_norm",
    ]  # fmt: skip
    assert list(raw["history"][0]) == ["update", "cost", "rollouts", "basis_changed", "basis_event"]
    assert list(raw["bases"][0]) == [
        "update", "centers", "widths", "cost_before", "cost_after", "kept",
    ]  # fmt: skip
    back = Result.from_json(path)
    assert back.cost == result.cost and back.errors == result.errors
    assert back.optimality == result.optimality
    assert back.history == result.history
    np.testing.assert_array_equal(back.q, result.q)
    np.testing.assert_array_equal(back.bases[0].widths, result.bases[0].widths)
    assert back.to_dict() == raw


@pytest.mark.parametrize("how", ["absent", "null"])
def test_a_file_from_before_the_certificate_still_reads(result, tmp_path, how):
    d = json.loads(json.dumps(result.to_dict()))
    if how == "absent":
        del d["optimality"]
    else:
        d["optimality"] = None
    path = tmp_path / "old.json"
    path.write_text(json.dumps(d))
    back = Result.from_json(path)
    assert back.optimality is None
    np.testing.assert_array_equal(back.q, result.q)
    assert back.to_dict()["optimality"] is None  # written back as null, the other keys as read
    assert {k: v for k, v in back.to_dict().items() if k != "optimality"} == {
        k: v for k, v in d.items() if k != "optimality"
    }


def test_the_certificate_is_typed_and_consistent(result):
    o = result.optimality
    assert isinstance(o, Optimality)
    assert o.bound <= o.optimum <= result.cost.total
    assert o.optimizer_gap == pytest.approx(result.cost.total / o.optimum - 1, rel=1e-12)
    assert o.basis_gap == pytest.approx(o.optimum / o.bound - 1, rel=1e-12)
    assert o.basis_term == pytest.approx(result.cost.terms["basis"], rel=1e-12)  # same basis
    assert result.timing["certificate_s"] == o.seconds > 0


def _damage(d: dict, where: str, value: object) -> dict:
    *path, last = where.split(".")
    node = d
    for key in path:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is KeyError:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return d


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [
        ("timing", "x", "timing must be a dict"),
        ("cost", KeyError, "the file lacks 'cost'"),
        ("cost.terms", KeyError, "cost lacks 'terms'"),
        ("cost.total", "12", "cost.total must be a number, got the text '12'"),
        ("cost.total", float("nan"), "cost.total must be finite"),
        ("errors.vias", KeyError, "errors lacks 'vias'"),
        ("errors.vias.0.joint_rad", None, "errors.vias[0].joint_rad must be a number, got null"),
        ("history.0.update", 1.5, "history[0].update must be a whole number"),
        ("seed", True, "seed must be a whole number, got true/false"),
        ("q", [[0.0, 0.0, 0.0]], "q must have shape"),
        ("ee_path", [[0.0, 0.0]], "ee_path must have shape"),
        ("basis.widths", [[1.0]], "basis.widths must have shape (3 × 10)"),
        ("vias.0.q", [0.0, "a", 0.0], "vias[0].q must be an array of numbers"),
        ("optimality", [1.0], "optimality must be a JSON object, got a list"),
        ("optimality.bound", KeyError, "optimality lacks 'bound'"),
        ("optimality.basis_gap", "0.1", "optimality.basis_gap must be a number"),
    ],
)
def test_damaged_results_name_the_file_and_the_field(result, tmp_path, where, value, message):
    d = json.loads(json.dumps(result.to_dict()))
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_damage(d, where, value)))
    with pytest.raises(ap.ResultError) as err:
        Result.from_json(path)
    assert str(path) in str(err.value) and message in str(err.value), str(err.value)


@pytest.mark.parametrize("text", ["", "[1, 2]", '{"robot": ', "\u00e9t\u00e9"])
def test_garbage_is_our_error(tmp_path, text):
    path = tmp_path / "g.json"
    path.write_text(text)
    with pytest.raises(ap.ResultError, match="not"):
        Result.from_json(path)
    with pytest.raises(ap.ResultError):
        Result.from_dict([1, 2])
    with pytest.raises(ap.ResultError, match="lacks 'robot'"):
        Result.from_dict({})


def test_reprs_are_a_few_lines(result):
    text = repr(result)
    assert len(text.splitlines()) == 3 and len(text) < 400
    assert text.startswith("Result('scara', 'alts', seed 0: ")
    assert "cost " in text and " rad / " in text and "goal " in text
    task = ap.paper_task("scara", via=1.5)
    assert repr(task) == "Task('scara', 3 joints, 1 via at 1.5 s, 5 s, dt 0.01 s)"
    assert repr(task.robot) == "Robot('scara', 4 joints, frame 'ee', from scara)"
    assert "<b>alts</b> on scara" in result._repr_html_()  # the notebook view stays


def test_sample_follows_the_integrator_between_grid_points(result):
    q, qd, qdd = result.sample(result.t)  # on the grid: the result's own values, exactly
    assert np.array_equal(q, result.q) and np.array_equal(qd, result.qd)
    assert np.array_equal(qdd, result.qdd)
    i, s = 120, 0.004  # 40 % into step 120
    t = result.t[i] + s
    q, qd, qdd = result.sample(t)
    assert q.shape == qd.shape == qdd.shape == (3,)
    # semi-implicit Euler: q̈ held, q̇ linear to q̇ᵢ₊₁, q advancing at q̇ᵢ₊₁
    np.testing.assert_array_equal(qdd, result.qdd[i])
    np.testing.assert_allclose(qd, result.qd[i] + s * result.qdd[i], rtol=1e-12)
    np.testing.assert_allclose(q, result.q[i] + 0.4 * (result.q[i + 1] - result.q[i]), rtol=1e-9)
    np.testing.assert_allclose(result.qd[i] + result.dt * result.qdd[i], result.qd[i + 1])
    assert result.sample([0.5, 1.0, 4.999])[0].shape == (3, 3)
    for bad in (-0.01, 5.01, float("nan")):
        with pytest.raises(ap.AltsPinError, match=r"within \[0, 5\] s"):
            result.sample(bad)


def test_exports_are_methods_of_the_result(result, tmp_path):
    from alts_pin import export

    csv = result.to_csv(tmp_path / "r.csv")
    assert csv.read_text() == export.write_csv(result, tmp_path / "same.csv").read_text()
    yaml_path = result.to_trajectory(tmp_path / "r.yaml")
    assert yaml_path.read_text().startswith("header:")
    js = result.to_trajectory(tmp_path / "r.json")
    assert json.loads(js.read_text())["joint_names"] == result.joint_names
