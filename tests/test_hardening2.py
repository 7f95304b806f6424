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
import time
from pathlib import Path

import numpy as np
import pytest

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


def _run(*argv, cwd=None, memory_gb=2.0, timeout=60, env=None, **kw) -> subprocess.CompletedProcess:
    """The command in a process of its own, its address space capped (a bound on the work)."""
    cap = int(memory_gb * 2**30)

    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    pipes = {"stderr": subprocess.PIPE} if "stdout" in kw else {"capture_output": True}
    return subprocess.run(
        [sys.executable, "-m", "alts_pin", *argv],
        **pipes,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})},
        preexec_fn=limits,
        **kw,
    )


def _assert_one_line(proc: subprocess.CompletedProcess, code: int, message: str) -> None:
    lines = [x for x in proc.stderr.splitlines() if not x.startswith("alts-pin: warning:")]
    assert proc.returncode == code, (proc.returncode, proc.stderr[-800:])
    assert len(lines) == 1 and lines[0].startswith("alts-pin: error: "), proc.stderr[-800:]
    assert message in lines[0], lines[0]


# ---- 1. one document: the checks and Pinocchio read the same text ---------------------------
def _hidden(n_joints: int) -> str:
    """A URDF whose real robot is hidden in an entity: what urdfdom used to build."""
    inner = planar_urdf(n_joints).split("?>", 1)[1].replace("<", "&lt;").replace('"', "&quot;")
    return (
        f'<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY h "{inner}">]>'
        '<robot name="decoy"><link name="a"/></robot>'
    )


@pytest.mark.parametrize("joints", [5000, 1000])  # a SIGSEGV, and 22 GiB in a 200 kB file
def test_a_robot_hidden_in_a_doctype_is_refused_not_built(joints, tmp_path):
    urdf = tmp_path / "hidden.urdf"
    urdf.write_text(_hidden(joints))
    t0 = time.perf_counter()
    proc = _run("plan", "--urdf", str(urdf), "--start", "0", "--goal", "1", memory_gb=1.5)
    _assert_one_line(proc, 1, "has a DOCTYPE (DTD): a URDF is plain XML")  # no SIGSEGV (-11)
    assert time.perf_counter() - t0 < 30 and list(tmp_path.iterdir()) == [urdf]


@pytest.mark.parametrize(
    "decl",
    [
        '<!ENTITY x SYSTEM "file:///etc/passwd">',
        '<!ENTITY a "aaaaaaaaaa"><!ENTITY x "&a;&a;&a;&a;&a;&a;&a;&a;">',
        '<!ENTITY % p SYSTEM "http://127.0.0.1:9/dtd"> %p;',
    ],
)
def test_entities_of_any_kind_are_refused(decl, tmp_path):
    text = planar_urdf(2).replace("<robot ", f"<!DOCTYPE robot [{decl}]><robot ", 1)
    with pytest.raises(ap.RobotError, match=r"DOCTYPE|entity"):
        ap.load_robot(_write(tmp_path, text))


def _write(tmp_path, text, name="u.urdf", encoding="utf-8") -> str:
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return str(path)


def test_pinocchio_builds_the_checked_text_the_same_robot_in_any_encoding(tmp_path):
    text = planar_urdf(3).replace('name="q2"', 'name="q\u00e9"')
    utf8 = ap.load_robot(_write(tmp_path, text))
    for encoding in ("utf-16", "latin-1", "ascii"):
        declared = text.replace(
            '<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding}"?>'
        )
        declared = declared if encoding != "ascii" else declared.replace("\u00e9", "&#233;")
        other = ap.load_robot(_write(tmp_path, declared, f"{encoding}.urdf", encoding))
        assert other.joint_names == utf8.joint_names == ("q1", "q\u00e9", "q3")
        q = np.array([0.3, -0.2, 0.5])
        assert np.array_equal(other.position(q), utf8.position(q))
    # an encoding the parser does not know is one clear line, not a second reading of the file
    for encoding in ("utf-32", "utf-16-le", "bogus"):
        other = text.replace(
            '<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding}"?>'
        )
        data = other.encode("utf-8" if encoding == "bogus" else encoding)
        (tmp_path / "odd.urdf").write_bytes(data)
        with pytest.raises(ap.RobotError, match=r"not well-formed XML|cannot read its encoding"):
            ap.load_robot(tmp_path / "odd.urdf")
    # the model was built from the checked text, which is what the robot keeps for its meshes
    assert "DOCTYPE" not in utf8.urdf_xml and utf8.urdf_xml.startswith("<robot")


def test_nesting_size_and_element_count_are_bounded_while_parsing(tmp_path):
    deep = planar_urdf(2).replace("</robot>", "<a>" * 100_000 + "</a>" * 100_000 + "</robot>")
    with pytest.raises(ap.RobotError, match="elements nest more than 64 deep"):
        ap.load_robot(_write(tmp_path, deep))
    many = planar_urdf(2).replace("</robot>", "<x/>" * 250_000 + "</robot>")
    with pytest.raises(ap.RobotError, match="more than 200,000 XML elements"):
        ap.load_robot(_write(tmp_path, many))
    huge = tmp_path / "huge.urdf"
    huge.write_bytes(b" " * (16 * 2**20 + 1))
    with pytest.raises(ap.RobotError, match="at most 16,777,216 are read"):
        ap.load_robot(huge)


def test_a_model_whose_data_would_not_fit_is_refused_before_pinocchio_builds_it(tmp_path):
    # 250 joints is inside the 300-joint bound, but Pinocchio's data takes 72·nv³ bytes (~1.1
    # GiB here): refused on the XML, under a 1 GiB cap where building it would end in
    # a MemoryError
    urdf = _write(tmp_path, planar_urdf(250))
    proc = _run("plan", "--urdf", urdf, "--start", "0", "--goal", "1", memory_gb=1.0)
    _assert_one_line(proc, 1, "250 movable degrees of freedom: Pinocchio's model data alone")


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        ("0 0 0", "an axis needs three numbers, not all zero"),
        ("1e-200 1e-200 0", "of norm at least 1e-06"),
        ("5e-324 0 0", "of norm at least 1e-06"),
        ("0 0", "expected 3 number(s)"),
        ("0 0 nan", "every number must be finite"),
    ],
)
def test_axes_that_underflow_or_are_not_three_numbers_are_refused(axis, message, tmp_path):
    text = planar_urdf(2).replace('<axis xyz="0 0 1"/>', f'<axis xyz="{axis}"/>', 1)
    with pytest.raises(ap.RobotError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ap.load_robot(_write(tmp_path, text))


def test_an_axis_of_another_length_is_normalised(tmp_path):
    unit = ap.load_robot(_write(tmp_path, planar_urdf(2), "unit.urdf"))
    long = planar_urdf(2).replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 3e-5"/>', 1)
    scaled = ap.load_robot(_write(tmp_path, long, "long.urdf"))
    q = np.array([0.7, -0.4])
    np.testing.assert_allclose(scaled.position(q), unit.position(q), atol=1e-15)


def _tree(extra: str) -> str:
    return planar_urdf(2).replace("</robot>", f"{extra}</robot>")


_FIXED = '<joint name="{n}" type="fixed"><parent link="{p}"/><child link="{c}"/></joint>'


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ('<link name="link1"/>', "two links are named 'link1'"),
        (_FIXED.format(n="q1", p="ee", c="x") + '<link name="x"/>', "two joints are named 'q1'"),
        (_FIXED.format(n="k", p="ee", c="link1"), "link 'link1' is the child of two joints"),
        ('<link name="island"/>', "one root link, this one has 2"),
        (_FIXED.format(n="k", p="ee", c="nowhere"), "names link 'nowhere', which is not a link"),
        ('<joint name="k" type="ball"><parent link="ee"/><child link="x"/></joint><link name="x"/>',
         "has type 'ball'"),
        ('<joint name="k" type="fixed"><child link="x"/></joint><link name="x"/>',
         "needs one <parent link=...>"),
    ],
)  # fmt: skip
def test_tree_defects_are_named(extra, message, tmp_path):
    with pytest.raises(ap.RobotError, match=message.replace("(", r"\(")):
        ap.load_robot(_write(tmp_path, _tree(extra)))


def test_a_cycle_is_refused(tmp_path):
    text = planar_urdf(2).replace('<parent link="base_link"/>', '<parent link="ee"/>', 1)
    with pytest.raises(ap.RobotError, match=r"one root link|cycle"):
        ap.load_robot(_write(tmp_path, text))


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
        proc = _run("plan", "--urdf", "scara", *FAST, "--json", str(out), stdout=full)
    _assert_one_line(proc, 1, "stdout: No space left on device")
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
    _assert_one_line(proc, 1, f"cannot write {out}: File too large")
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone too


def test_an_ascii_terminal_and_a_missing_tmpdir_are_no_traceback(tmp_path):
    urdf = _named_urdf(tmp_path, ["\u00e9l\u00e9", "\U0001f916"])
    env = {"PYTHONIOENCODING": "ascii", "TMPDIR": str(tmp_path / "gone"), "LC_ALL": "C"}
    proc = _run("plan", "--urdf", urdf, "--start", "0,0", "--goal", "1,1", *FAST, env=env)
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
