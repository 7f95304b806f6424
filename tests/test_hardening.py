"""Issue 13's cases, each run as a user would: the exit code, the one line, no stray file.

docs/reliability.md lists them with the bounds and where each is checked.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.cli import main
from alts_pin.urdfgen import planar_urdf

ROOT = Path(__file__).resolve().parents[1]
CUSTOM = ["plan", "--urdf", "scara", "--start", "0,0,0,0", "--goal", "0.5,0.5,0,0"]
FAST = ["--method", "ilwr-exact"]


def _one_line(capfd) -> tuple[str, str]:
    cap = capfd.readouterr()
    errors = [x for x in cap.err.splitlines() if not x.startswith("alts-pin: warning:")]
    assert len(errors) == 1 and errors[0].startswith("alts-pin: error: "), cap.err
    assert "Traceback" not in cap.err
    return errors[0], cap.out


def _urdf(tmp_path, text: str) -> str:
    path = tmp_path / "u.urdf"
    path.write_text(text)
    return str(path)


CASES = [
    # tracebacks before
    (["plan", "--urdf", "scara", "--seed", "-1"], 1, "seed must be a whole number >= 0"),
    (["plan", "--urdf", "scara", "--ik-seed", "-1"], 2, "--ik-seed: expected a whole number"),
    (["plan", "--urdf", "scara", "--set", "alpha_x=1e300"], 1, r"alpha_x must be in (0, 10000]"),
    ([*CUSTOM, "--duration", "1e7"], 1, "at most 20000 are planned"),
    (["reproduce", "--robot", "scara", "--via-times", "1:2:1e-9"], 1, "at most 1000 per sweep"),
    (["reproduce", "--robot", "scara", "--seeds", "100000000"], 1, "seeds must be a whole number"),
    # unbounded work before
    ([*CUSTOM, "--dt", "1e-6"], 1, "at most 20000 are planned: use a larger dt"),
    (["plan", "--urdf", "scara", "--updates", "1000000000"], 1, "updates must be in [1, 100000]"),
    (["reproduce", "--robot", "scara", "--jobs", "1000"], 2, "--jobs: expected -1"),
    # misleading before
    (["plan", "--urdf", "scara", "--noise", "1e300"], 1, "noise must be in [0, 1e+06]"),
    (["plan", "--urdf", "scara", "--set", "tau_x=1e-9"], 1, "too coarse for the transformation"),
    (["plan", "--urdf", "scara", "--set", "ridge=1e308"], 1, "ridge must be in [0, 1000]"),
    (["plan", "--urdf", "scara", "--set", "eliteness=1e308"], 1, "eliteness must be in (0, 1000]"),
    (["plan", "--urdf", "scara", "--via", "1e-300"], 1, "at least one step after the start"),
    ([*CUSTOM, "--joints", ","], 2, "--joints: expected comma-separated joint names"),
    # silently wrong before
    (["plan", "--urdf", "scara", "--start", "0,,0,0", "--goal", "0,0,0,0"], 2, "--start: expected"),
    (["plan", "--urdf", "scara", "--json", ""], 2, "--json: give a file name"),
    (["reproduce", "--robot", "scara", "--methods", ","], 2, "--methods: expected"),
    (["plan", "--urdf", "scara", "--json", "T/a", "--html", "T/a"], 2, "name the same file"),
    (["plan", "--urdf", "scara", "--plot", "T"], 1, "is a folder"),
]


@pytest.mark.parametrize(("argv", "code", "message"), CASES, ids=lambda x: str(x)[:40])
def test_each_case_is_one_line_and_leaves_nothing(argv, code, message, tmp_path, capfd):
    argv = [a.replace("T/", f"{tmp_path}/") if a != "T" else str(tmp_path) for a in argv]
    assert main(argv) == code
    line, out = _one_line(capfd)
    assert message in line, line
    assert "updates, " not in out  # nothing was planned
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("joint", "message"),
    [
        ('<origin xyz="0 0 1e308"/><axis xyz="0 0 1"/>', "every number must be finite"),
        ('<origin xyz="0 0 nan"/><axis xyz="0 0 1"/>', "every number must be finite"),
        ('<origin xyz="0 0 0.1"/><axis xyz="0 0 0"/>', "an axis needs three numbers, not all zero"),
    ],
)
def test_urdfs_a_plan_cannot_use_are_refused(joint, message, tmp_path, capfd):
    text = (
        '<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
        f'<parent link="a"/><child link="b"/>{joint}'
        '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>'
    )
    assert main(["plan", "--urdf", _urdf(tmp_path, text), "--start", "0", "--goal", "1"]) == 1
    assert message in _one_line(capfd)[0]


def test_a_huge_urdf_is_refused_before_pinocchio_builds_it(tmp_path, capfd):
    t0 = time.perf_counter()
    argv = ["plan", "--urdf", _urdf(tmp_path, planar_urdf(1000)), "--start", "0", "--goal", "1"]
    assert main(argv) == 1
    assert "has 1001 joints; at most 300 are loaded" in _one_line(capfd)[0]
    assert time.perf_counter() - t0 < 20  # refused on the XML, not after building 1000 links


def test_a_joint_without_velocity_limit_is_said(tmp_path, capfd):
    text = planar_urdf(2).replace('velocity="2"', 'velocity="0"')
    argv = ["plan", "--urdf", _urdf(tmp_path, text), "--start", "0,0", "--goal", "1,1", *FAST]
    assert main(argv) == 0
    assert "has no velocity limit in the URDF (velocity 0 or missing)" in capfd.readouterr().err


@pytest.mark.parametrize(
    ("damage", "code", "message"),
    [
        (lambda d: d.pop("timing"), 0, None),
        (lambda d: d["cost"].pop("terms"), 1, "cost lacks 'terms'"),
        (lambda d: d["errors"].pop("vias"), 1, "errors lacks 'vias'"),
        (lambda d: d["cost"].update(total="12"), 1, "cost.total must be a number"),
    ],
)
def test_show_names_the_damaged_field(damage, code, message, tmp_path, capfd):
    path = tmp_path / "r.json"
    assert main(["plan", "--urdf", "scara", *FAST, "--json", str(path)]) == 0
    capfd.readouterr()
    d = json.loads(path.read_text())
    damage(d)
    path.write_text(json.dumps(d))
    assert main(["show", str(path)]) == code
    if message:
        line, _ = _one_line(capfd)
        assert str(path) in line and message in line


def test_library_calls_raise_our_errors():
    task = ap.paper_task("scara")
    with pytest.raises(ap.ConfigError, match="seed must be a whole number"):
        ap.plan(task, "ilwr-exact", seed=1.5)
    with pytest.raises(ap.TaskError, match="demo must be a pair"):
        ap.plan(task, "ilwr-exact", demo="hello")
    res = ap.plan(task, "ilwr-pi2", seed=np.int64(1), updates=3.0, noise=np.float64(5))
    assert len(res.history) == 3 and res.seed == 1
    with pytest.raises(ap.ResultError):
        ap.Result.from_dict({})


def test_outputs_follow_the_umask_and_devices_are_written_directly(tmp_path, capfd):
    old = os.umask(0o022)
    try:
        path = tmp_path / "r.json"
        assert main(["plan", "--urdf", "scara", *FAST, "--json", str(path)]) == 0
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644
    assert main(["plan", "--urdf", "scara", *FAST, "--json", "/dev/null"]) == 0
    assert Path("/dev/null").is_char_device()
    assert main(["plan", "--urdf", "scara", *FAST, "--csv", "/dev/full"]) == 1
    assert "No space left on device" in _one_line(capfd)[0]


def _cli(*argv, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "alts_pin", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        # Ctrl-C as a terminal delivers it: a test run in the background of a non-interactive
        # shell inherits SIGINT ignored, and Python then never installs its handler
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        **kw,
    )


def test_ctrl_c_while_starting_or_planning_is_one_line(tmp_path):
    # during the library's imports (Python's own start-up, the first ~50 ms, is not ours to
    # catch), and during planning
    for delay in (0.3, 1.2):
        long_plan = ["--method", "ilwr-pi2", "--updates", "20000"]  # seconds: still planning
        proc = _cli("plan", "--urdf", "planar10", *long_plan, "--json", str(tmp_path / "r.json"))
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        # 130, or killed by SIGINT itself (-2, what a shell also shows as 130): both say
        # "interrupted"; what the user must see is the one line and no traceback
        assert proc.returncode in (130, -signal.SIGINT), (proc.returncode, err)
        assert err.strip() == "alts-pin: error: interrupted", err
    assert list(tmp_path.iterdir()) == []


def test_a_closed_stdout_keeps_the_written_file(tmp_path):
    out = tmp_path / "r.json"
    proc = _cli("plan", "--urdf", "scara", *FAST, "--json", str(out))
    proc.stdout.close()  # the reader went away (`| head -1`)
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert json.loads(out.read_text())["method"] == "ilwr-exact"


def test_sigterm_ends_a_sweep_like_ctrl_c_and_its_workers_with_it(tmp_path):
    proc = _cli(
        "reproduce", "--robot", "planar10", "--seeds", "20", "--jobs", "2", "--quiet",
        "--out", str(tmp_path / "s"), start_new_session=True,
    )  # fmt: skip
    time.sleep(6)  # the workers are running
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    assert "interrupted; the finished runs are in" in err and "Traceback" not in err, err
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:  # every process of the sweep's session has ended
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.5)
    else:
        pytest.fail("worker processes outlived the sweep by 20 s")


def test_sigkill_of_a_sweep_leaves_no_worker_behind(tmp_path):
    proc = _cli(
        "reproduce", "--robot", "planar10", "--seeds", "20", "--jobs", "2", "--quiet",
        "--out", str(tmp_path / "s"), start_new_session=True,
    )  # fmt: skip
    runs = tmp_path / "s" / "runs.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not runs.exists() or runs.read_text().count("\n") < 4):
        time.sleep(0.2)  # both workers have run tasks (a worker that never got one idles
    # until loky's own timeout: docs/reliability.md)
    proc.kill()  # SIGKILL: no handler runs in the sweep's process
    _, err = proc.communicate(timeout=30)  # what the workers and loky's tracker still said
    assert "resource_tracker" not in err and "Traceback" not in err, err
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:  # the workers notice within a second or two
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)
    pytest.fail("worker processes outlived a SIGKILLed sweep by 20 s")
