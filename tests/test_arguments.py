"""The public API checks its arguments (issue 22 §7): a wrong type or shape is our own error that
names the argument; no string is iterated as a list; no integer is read as a file descriptor."""

import math
import os

import numpy as np
import pytest

import alts_pin as ap
from alts_pin import demo, export, viz


@pytest.fixture(scope="module")
def scara():
    robot = ap.load_robot("scara")
    task = ap.paper_task(robot)
    return robot, task, ap.plan(task, "ilwr-exact")


P3 = [0.1, 0.1, 0.0]


def _long_task():
    """planar10 over 20,000 steps: 1000 rollouts of it would need ~9.4 GiB."""
    return ap.make_task("planar10", np.zeros(10), np.full(10, 0.5), duration=200.0, dt=0.01)


CASES = {
    # plan
    "plan(None)": (lambda r, t, s: ap.plan(None), ap.TaskError, "task must be a Task"),
    "plan method list": (lambda r, t, s: ap.plan(t, ["alts"]), ap.ConfigError, "method must be"),
    "plan demo scalars": (lambda r, t, s: ap.plan(t, "ilwr-exact", demo=(1, 2)), ap.TaskError,
                          "demonstration times must be a list"),
    "plan accel text": (lambda r, t, s: ap.plan(t, "ilwr-exact", acceleration_limit="x"),
                        ap.TaskError, "acceleration_limit must be numbers"),
    "plan progress": (lambda r, t, s: ap.plan(t, "ilwr-pi2", updates=2, progress=1),
                      ap.TaskError, "progress must be a function"),
    "plan updates None": (lambda r, t, s: ap.plan(t, "ilwr-pi2", updates=None), ap.ConfigError,
                          "option updates must be a value, got None"),
    "plan seed None": (lambda r, t, s: ap.plan(t, "ilwr-exact", seed=None), ap.ConfigError,
                       "seed must be a whole number"),
    "plan memory": (lambda r, t, s: ap.plan(_long_task(), "ilwr-pi2", rollouts=1000),
                    ap.ConfigError, "this plan would take ~9.4 GiB of memory (1000 rollouts"),
    # make_task
    "make_task robot None": (lambda r, t, s: ap.make_task(None, P3, P3), ap.TaskError,
                             "robot must be a Robot"),
    "make_task start text": (lambda r, t, s: ap.make_task(r, "abc", P3), ap.TaskError,
                             "start must be a list of numbers"),
    "make_task start dict": (lambda r, t, s: ap.make_task(r, {}, P3), ap.TaskError, "start must"),
    "make_task start letters": (lambda r, t, s: ap.make_task(r, ["a"] * 3, P3), ap.TaskError,
                                "start must hold numbers"),
    "make_task start object": (lambda r, t, s: ap.make_task(r, object(), P3), ap.TaskError,
                               "start must be"),
    "make_task vias int": (lambda r, t, s: ap.make_task(r, P3, P3, vias=5), ap.TaskError,
                           "vias must be a list of (time, value) pairs"),
    "make_task vias text": (lambda r, t, s: ap.make_task(r, P3, P3, vias="ab"), ap.TaskError,
                            "vias must be a list"),
    "make_task via time": (lambda r, t, s: ap.make_task(r, P3, P3, vias=[(math.nan, P3)]),
                           ap.TaskError, "vias[0] time must be a finite number"),
    "make_task joints int": (lambda r, t, s: ap.make_task(r, P3, P3, joints=5), ap.TaskError,
                             "joints must be joint names"),
    "make_task duration text": (lambda r, t, s: ap.make_task(r, P3, P3, duration="5"),
                                ap.TaskError, "duration must be a number"),
    "make_task rng int": (lambda r, t, s: ap.make_task(r, P3, P3, rng=1), ap.TaskError,
                          "rng must be a numpy.random.Generator"),
    "make_task cartesian text": (lambda r, t, s: ap.make_task(r, P3, P3, cartesian="yes"),
                                 ap.TaskError, "cartesian must be True or False"),
    "make_task far target": (lambda r, t, s: ap.make_task(r, [1e308] * 3, P3, cartesian=True),
                             ap.TaskError, "beyond ±1e+06 m"),
    # paper_task
    "paper_task None": (lambda r, t, s: ap.paper_task(None), ap.TaskError, "robot must be"),
    "paper_task int": (lambda r, t, s: ap.paper_task(5), ap.TaskError, "robot must be"),
    "paper_task two_via": (lambda r, t, s: ap.paper_task(r, two_via="x"), ap.TaskError,
                           "two_via must be True or False"),
    "paper_task rng": (lambda r, t, s: ap.paper_task(r, rng=3), ap.TaskError, "rng must be"),
    "paper_task duration": (lambda r, t, s: ap.paper_task(r, duration="5"), ap.TaskError,
                            "duration must be a number"),
    # load_robot
    "load_robot None": (lambda r, t, s: ap.load_robot(None), ap.RobotError,
                        "name_or_path must be a file name"),
    "load_robot int": (lambda r, t, s: ap.load_robot(5), ap.RobotError, "name_or_path must be"),
    "load_robot bytes": (lambda r, t, s: ap.load_robot(b"scara"), ap.RobotError,
                         "name_or_path must be"),
    "load_robot empty": (lambda r, t, s: ap.load_robot(""), ap.RobotError, "got ''"),
    "load_robot frame": (lambda r, t, s: ap.load_robot("scara", frame=5), ap.RobotError,
                         "frame must be a non-empty string"),
    "load_robot dirs text": (lambda r, t, s: ap.load_robot("scara", package_dirs="abc"),
                             ap.RobotError, "package_dirs must be a list of folders, got one str"),
    "load_robot dirs int": (lambda r, t, s: ap.load_robot("scara", package_dirs=5),
                            ap.RobotError, "package_dirs must be a list"),
    "load_robot dirs [5]": (lambda r, t, s: ap.load_robot("scara", package_dirs=[5]),
                            ap.RobotError, "package_dirs[0] must be a file name"),
    # Result
    "from_json None": (lambda r, t, s: ap.Result.from_json(None), ap.ResultError,
                       "path must be a file name"),
    "from_json NUL": (lambda r, t, s: ap.Result.from_json("x\0"), ap.ResultError,
                      "path must be a file name"),
    "to_json int": (lambda r, t, s: s.to_json(3), ap.ResultError, "path must be a file name"),
    "to_json missing folder": (lambda r, t, s: s.to_json("/proc/none/r.json"), ap.OutputError
                               if hasattr(ap, "OutputError") else ap.AltsPinError,
                               "cannot write /proc/none/r.json"),
    # the viewer
    "animate None": (lambda r, t, s: viz.animate(None), ap.AltsPinError, "result must be"),
    "animate robot int": (lambda r, t, s: viz.animate(s, 5), ap.RobotError, "robot must be"),
    "animate fps 0": (lambda r, t, s: viz.animate(s, r, max_fps=0), ap.AltsPinError,
                      "max_fps must be a positive finite number"),
    "animate viewer": (lambda r, t, s: viz.animate(s, r, 5), ap.AltsPinError,
                       "viewer must be a meshcat.Visualizer"),
    "static_html hide int": (lambda r, t, s: viz.static_html(s, r, hide=5), ap.AltsPinError,
                             "hide must be a part name"),
    "static_html time": (lambda r, t, s: viz.static_html(s, r, time="a"), ap.AltsPinError,
                         "time must be a number"),
    "write_html path": (lambda r, t, s: viz.write_html(s, None, r), ap.AltsPinError,
                        "path must be a file name"),
    "robot_of None": (lambda r, t, s: viz.robot_of(None), ap.RobotError, "result must be"),
    "robot_of dirs": (lambda r, t, s: viz.robot_of(s, package_dirs="abc"), ap.RobotError,
                      "package_dirs must be a list"),
    # exports and demonstrations
    "write_csv result": (lambda r, t, s: export.write_csv(5, "x.csv"), ap.AltsPinError,
                         "result must be a Result"),
    "write_csv path": (lambda r, t, s: export.write_csv(s, 1), ap.AltsPinError, "path must be"),
    "thin points": (lambda r, t, s: export.thin(s, points=2), ap.AltsPinError,
                    "give at least 3"),
    "stamp": (lambda r, t, s: export.joint_trajectory(s, stamp=-1), ap.AltsPinError,
              "the stamp must be in [0, 2^31) s"),
    "read_csv joints": (lambda r, t, s: demo.read_csv("/dev/null", joints=5), ap.TaskError,
                        "joints must be a list of joint names"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_misuse_raises_our_error_naming_the_argument(case, scara):
    call, error, message = CASES[case]
    with pytest.raises(error) as info:
        call(*scara)
    assert message in str(info.value), str(info.value)


def test_a_string_is_one_name_not_its_letters(scara, tmp_path):
    robot, _, res = scara
    page = viz.static_html(res, robot, hide="robot")  # was: "cannot hide b, o, r, t"
    assert '"hide": ["robot"]' in page.replace("hide: ", '"hide": ')


def test_an_integer_path_never_reads_or_writes_a_descriptor(scara, tmp_path):
    _, _, res = scara
    r, w = os.pipe()
    try:
        for call in (lambda: ap.Result.from_json(r), lambda: res.to_json(w)):
            with pytest.raises(ap.ResultError, match="must be a file name"):
                call()
        os.write(w, b"still open")
        assert os.read(r, 64) == b"still open"
    finally:
        os.close(r), os.close(w)


def test_good_arguments_still_plan(scara):
    robot, _, _ = scara
    custom = ap.make_task(robot, [0, 0, 0], [0.5, 0.5, 0.0], vias=[(1.5, np.array(P3))],
                          joints=("q1", "q2", "q3"), rng=np.random.default_rng(1),
                          cartesian=False)  # fmt: skip
    res = ap.plan(custom, "ilwr-exact", seed=np.int64(2), acceleration_limit=[5.0, 5.0, 5.0])
    assert res.seed == 2 and np.isfinite(res.q).all() and len(res.t) == 501
