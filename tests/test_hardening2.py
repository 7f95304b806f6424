"""Issue 22's cases (hardening, round two), each run as a user would: the exit code, the one line,
no partial file, the memory bound; docs/reliability.md lists them.

Crashes (SIGSEGV) and hangs cannot be caught in-process: those cases run the command in a
process of its own, with a memory cap and a timeout.
"""

import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from _cli import assert_one_line, run_cli

import alts_pin as ap
from alts_pin.cli import main
from alts_pin.urdfgen import planar_urdf

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--method", "ilwr-exact"]


def _one_line(capfd) -> tuple[str, str]:
    cap = capfd.readouterr()
    errors = [x for x in cap.err.splitlines() if not x.startswith("alts-pin: warning:")]
    assert len(errors) == 1 and errors[0].startswith("alts-pin: error: "), cap.err
    return errors[0], cap.out


def _write(tmp_path, text, name="u.urdf", encoding="utf-8") -> str:
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return str(path)


# ---- 2. outputs no name can break -----------------------------------------------------------
_NAMES = ["=HYPERLINK(x)", "+1", "-2", "@sum", " spaced ", "a,b", 'say "hi"', "line\nbreak",
          "\U0001f916 bot", "yes", "1e-05"]  # fmt: skip


def _named_urdf(tmp_path, names) -> str:
    text = planar_urdf(len(names))
    for k, name in reversed(list(enumerate(names, 1))):
        esc = name.replace("&", "&amp;").replace('"', "&quot;").replace("\n", "&#10;")
        text = text.replace(f'name="q{k}"', f'name="{esc}"')
    return _write(tmp_path, text, "named.urdf")


def test_names_no_csv_or_yaml_reader_misreads(tmp_path, capfd):
    import csv

    import yaml

    urdf = _named_urdf(tmp_path, _NAMES)
    start, goal = ",".join(["0"] * len(_NAMES)), ",".join(["1e-05"] * len(_NAMES))
    out, traj = tmp_path / "plan.csv", tmp_path / "t.yaml"
    base = ["plan", "--urdf", urdf, "--start", start, "--goal", goal, *FAST]
    assert main([*base, "--csv", str(out), "--trajectory", str(traj), "--points", "20"]) == 0
    header = next(csv.reader(out.open(newline="", encoding="utf-8")))
    cells = header[1 : 1 + len(_NAMES)]
    assert not any(c.startswith(("=", "+", "-", "@")) for c in cells)  # OWASP: a leading '
    assert cells[:4] == ["'=HYPERLINK(x)", "'+1", "'-2", "'@sum"] and cells[4] == " spaced "
    msg = yaml.safe_load(traj.read_text(encoding="utf-8"))  # PyYAML reads YAML 1.1
    assert msg["joint_names"] == _NAMES
    assert all(isinstance(x, float) for p in msg["points"] for x in p["positions"])
    assert msg["points"][-1]["positions"] == pytest.approx([1e-05] * len(_NAMES), abs=1e-6)
    capfd.readouterr()
    assert main([*base, "--demo", str(out)]) == 0  # every column found by its joint's name
    assert "demonstration:" not in capfd.readouterr().out  # t by name, same duration: no note


def test_strings_from_files_reach_the_terminal_without_control_characters(tmp_path, capfd):
    path = tmp_path / "r.json"
    assert main(["plan", "--urdf", "scara", *FAST, "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    d["robot"], d["method"] = "\x1b[2J\x1b]0;owned\x07scara", "ilwr\u202e-exact\x9b31m"
    d["warnings"] = ["joint \x1b[31mq1\x1b[0m\rspoofed"]
    path.write_text(json.dumps(d))
    capfd.readouterr()
    assert main(["show", str(path)]) == 0
    cap = capfd.readouterr()
    text = cap.out + cap.err
    assert "ilwr-exact" in text and not any(c in text for c in "\x1b\x07\x9b\u202e")


# ---- 3. show is bounded ---------------------------------------------------------------------
def _result_file(tmp_path, **fields) -> Path:
    path = tmp_path / "r.json"
    if not path.exists():
        assert main(["plan", "--urdf", "scara", *FAST, "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    d.update(fields)
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize("urdf", ["/dev/zero", "FIFO", "DIR"])
def test_show_hashes_the_urdf_field_only_as_a_bounded_regular_file(urdf, tmp_path, capfd):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    target = {"FIFO": str(fifo), "DIR": str(tmp_path)}.get(urdf, urdf)
    path = _result_file(tmp_path, urdf=target, urdf_sha256="0" * 64)
    capfd.readouterr()
    signal.alarm(20)  # a hang (a FIFO opened to read waits for a writer) fails, not blocks
    try:
        assert main(["show", str(path)]) == 0
    finally:
        signal.alarm(0)
    err = capfd.readouterr().err
    assert "cannot be read" in err and "not a regular file" in err, err


def test_show_refuses_a_result_beyond_the_step_bound_before_building_it(tmp_path, capfd):
    path = _result_file(tmp_path, t=[0.01 * k for k in range(20_002)])
    capfd.readouterr()
    assert main(["show", str(path)]) == 1
    assert "t has 20002 times; a plan has at most 20001" in _one_line(capfd)[0]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 100_000, "nested too deep"),
        ('{"a": ' + "9" * 5000 + "}", "integer string conversion"),
        ("[" + ",".join(["{}"] * 10_000_001) + "]", "JSON values; a result has at most"),
        ('{"t": 1e400}', "lacks"),
        ("\ufeff{}", "bad JSON"),
    ],
)
def test_show_turns_any_json_shape_into_one_line(text, message, tmp_path, capfd):
    path = tmp_path / "shape.json"
    path.write_text(text, encoding="utf-8")
    assert main(["show", str(path)]) == 1
    assert message in _one_line(capfd)[0]


def test_a_result_read_from_a_device_or_a_descriptor_is_refused(tmp_path):
    with pytest.raises(ap.ResultError, match="is a character device, not a regular file"):
        ap.Result.from_json("/dev/zero")
    r, w = os.pipe()
    try:
        with pytest.raises(ap.ResultError, match="must be a file name"):
            ap.Result.from_json(r)  # never reads (nor closes) descriptor r
        os.write(w, b"x")
        assert os.read(r, 1) == b"x"
    finally:
        os.close(r), os.close(w)


# ---- 5. nothing lost to a failing stdout; no NaN written unannounced ------------------------
def test_a_full_stdout_loses_no_file(tmp_path):
    out = tmp_path / "r.json"
    with open("/dev/full", "w") as full:
        proc = run_cli("plan", "--urdf", "scara", *FAST, "--json", str(out), stdout=full)
    assert_one_line(proc, 1, "stdout: No space left on device")
    assert json.loads(out.read_text())["method"] == "ilwr-exact"


def test_to_json_of_a_non_finite_result_is_refused_naming_the_field(tmp_path):
    res = ap.plan(ap.paper_task("scara"), "ilwr-exact")
    res.q[7, 1] = float("nan")
    with pytest.raises(ap.ResultError, match=r"q\[7\]\[1\] is not a finite number"):
        res.to_json(tmp_path / "r.json")
    assert list(tmp_path.iterdir()) == []


def test_a_cost_of_1e308_in_runs_jsonl_never_reaches_a_table(tmp_path):
    from alts_pin.paper.runs import load_runs

    rec = {"key": "k", "settings": {"seed": 0}, "cost": {"total": 1e308, "terms": {}},
           "trajectory_cost": 1.0, "via_error_rad": 0.0, "curve": {}}  # fmt: skip
    path = tmp_path / "runs.jsonl"
    path.write_text(json.dumps(rec) + "\n")
    said = []
    assert load_runs(path, warn=said.append) == {}
    assert "line 1 skipped (no valid 'cost.total' (a number within ±1e+100))" in said[0]


# ---- 6. limits of the process ---------------------------------------------------------------
def test_a_file_size_limit_is_one_line_and_no_partial_file(tmp_path):
    out = tmp_path / "r.json"

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (50_000, 50_000))

    proc = subprocess.run(
        [sys.executable, "-m", "alts_pin", "plan", "--urdf", "scara", *FAST, "--json", str(out)],
        capture_output=True, text=True, timeout=60, preexec_fn=small_files,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert_one_line(proc, 1, f"cannot write {out}: File too large")
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone too


def test_an_ascii_terminal_and_a_missing_tmpdir_are_no_traceback(tmp_path):
    urdf = _named_urdf(tmp_path, ["\u00e9l\u00e9", "\U0001f916"])
    env = {"PYTHONIOENCODING": "ascii", "TMPDIR": str(tmp_path / "gone"), "LC_ALL": "C"}
    proc = run_cli("plan", "--urdf", urdf, "--start", "0,0", "--goal", "1,1", *FAST, env=env)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "\\xe9l\\xe9" in proc.stdout  # backslash-escaped, not a UnicodeEncodeError


# ---- 8. messages that name the thing --------------------------------------------------------
def _mesh_urdf(tmp_path, mesh: str) -> str:
    geometry = f'<geometry><mesh filename="{mesh}"/></geometry>'
    link = f'<link name="base_link"><visual>{geometry}</visual></link>'
    text = planar_urdf(2)
    start = text.index('<link name="base_link">')
    end = text.index("</link>", start) + len("</link>")
    return _write(tmp_path, text[:start] + link + text[end:], "mesh.urdf")


@pytest.mark.parametrize(
    ("mesh", "message"),
    [
        ("BAD", "mesh '{mesh}' of link 'base_link': Could not load resource"),
        ("package://nowhere/m.stl", "mesh 'package://nowhere/m.stl' of link 'base_link' not found"),
        ("FIFO", "is a named pipe (FIFO), not a mesh file"),
        ("/dev/zero", "is a character device, not a mesh file"),
        ("http://127.0.0.1/m.stl", "scheme http:// is not read"),
    ],
)  # fmt: skip
def test_a_mesh_that_fails_is_named_with_its_reason_before_planning(mesh, message, tmp_path, capfd):
    bad, fifo = tmp_path / "bad.stl", tmp_path / "pipe.stl"
    bad.write_text("not a mesh")
    os.mkfifo(fifo)
    mesh = {"BAD": str(bad), "FIFO": str(fifo)}.get(mesh, mesh)
    urdf = _mesh_urdf(tmp_path, mesh)
    html = tmp_path / "out.html"
    argv = ["plan", "--urdf", urdf, "--start", "0,0", "--goal", "1,1", *FAST, "--html", str(html)]
    assert main(argv) == 1
    line, out = _one_line(capfd)
    assert message.format(mesh=mesh) in line, line
    assert "updates" not in out and "weights solved" not in out and not html.exists()


def test_os_errors_name_their_file(tmp_path, capfd):
    assert main(["plan", "--urdf", "scara", *FAST, "--csv", "/dev/full"]) == 1
    assert "cannot write /dev/full: No space left on device" in _one_line(capfd)[0]
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert main(["plan", "--urdf", "scara", *FAST, "--json", str(fifo)]) == 1  # no hang
    assert f"cannot write {fifo}: no process reads this named pipe" in _one_line(capfd)[0]


def test_reproduce_in_a_deleted_working_folder_with_an_absolute_out(tmp_path):
    gone = tmp_path / "gone"
    gone.mkdir()
    argv = ["reproduce", "--robot", "scara", "--quick", "--seeds", "2", "--via-times", "1.5",
            "--methods", "ilwr-exact", "--jobs", "2", "--no-figures", "--quiet", "--profiles",
            "default", "--out", str(tmp_path / "out")]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-c", "import os, sys; os.chdir(sys.argv[1]); os.rmdir(sys.argv[1]); "
         "from alts_pin.cli import main; sys.exit(main(sys.argv[2:]))", str(gone), *argv],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err
    assert (tmp_path / "out" / "table.md").exists()


def _demo(tmp_path, rows: str) -> str:
    path = tmp_path / "demo.csv"
    path.write_text(rows)
    return str(path)


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("t,q1,q2,q3\n0,0,0,0\n1,1e308,0,0\n5,0.7,1.1,0\n", "line 3: a joint value beyond ±1e+06"),
        ("t,q1,q2,q3\n0,0,0,0\n1e-320,0.1,0.1,0\n", "lasts 1e-320 s, too short to be"),
        ("t,q1,q2,q3\n0,0,0,0\n" + "x" * 100_000 + "\n", "line 3: expected numbers, got 'xxx"),
        ("t,q1,q2,q3\n0,0,0,0\n" + "x" * 1_000_000 + "\n", "line 3: a cell longer than any"),
    ],
)  # fmt: skip
def test_a_bad_demonstration_is_blamed_on_the_demonstration(rows, message, tmp_path, capfd):
    argv = ["plan", "--urdf", "scara", *FAST, "--demo", _demo(tmp_path, rows)]
    assert main(argv) == 1
    line, _ = _one_line(capfd)
    assert message in line and "--noise" not in line and len(line) < 300, line[:300]


def test_a_demonstration_fifo_or_device_is_said_for_what_it_is(tmp_path, capfd):
    fifo = tmp_path / "demo.fifo"
    os.mkfifo(fifo)
    for path, what in ((fifo, "is a named pipe (FIFO), not a regular file"),
                       ("/dev/null", "is a character device, not a regular file")):  # fmt: skip
        assert main(["plan", "--urdf", "scara", *FAST, "--demo", str(path)]) == 1
        assert what in _one_line(capfd)[0]


def test_demo_reads_pandas_default_csv_and_quoted_csv_by_column_name(tmp_path, capfd):
    # DataFrame(...).to_csv(path) writes its unnamed index first: ",t,q1,q2,q3" then "0,0.0,..."
    rows = [(k, 0.05 * k, 0.1 * k, 0.2 * k, 0.0) for k in range(101)]
    pandas = ",t,q3,q1,q2\n" + "".join(f"{i},{t!r},{c!r},{a!r},{b!r}\n" for i, t, a, b, c in rows)
    quoted = '"time","q1","q2","q3"\n' + "".join(
        f'"{t!r}","{a!r}","{b!r}","{c!r}"\n' for _, t, a, b, c in rows
    )
    for text in (pandas, quoted):
        assert main(["plan", "--urdf", "scara", *FAST, "--demo", _demo(tmp_path, text)]) == 0
        assert "demonstration:" not in capfd.readouterr().out
    headless = "".join(f"{t!r},{a!r},{b!r},{c!r}\n" for _, t, a, b, c in rows)
    assert main(["plan", "--urdf", "scara", *FAST, "--demo", _demo(tmp_path, headless)]) == 0
    assert "no header: column 0 is the time" in capfd.readouterr().out
    named = "x,q1,q2,q3\n" + headless
    assert main(["plan", "--urdf", "scara", *FAST, "--demo", _demo(tmp_path, named)]) == 0
    assert "no column named t or time: column 0 ('x') is taken as the time" in (
        capfd.readouterr().out
    )
