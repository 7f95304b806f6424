"""The fuzz families of issue 22 (tests/fuzz.py runs them beside its command lines): hostile URDF
structure, the public API called with wrong things, result files of any JSON shape, and joint
names that try to break the exports.

Each `*_case` returns None when the input ended as it should (a result, or our own error) and a
string saying what went wrong otherwise; anything it raises is a finding too.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import random
from pathlib import Path

import numpy as np

# ---- hostile URDF structure ------------------------------------------------------------------
_JOINT = (
    '<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
    '<origin xyz="0 0 0.1"/><axis xyz="{axis}"/>'
    '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'
)


def _chain(n: int, axis: str = "0 0 1", names: list[str] | None = None) -> tuple[str, str]:
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(
        _JOINT.format(
            name=(names[k] if names else f"j{k}"), kind="revolute", parent=f"l{k}",
            child=f"l{k + 1}", axis=axis,
        )
        for k in range(n)
    )  # fmt: skip
    return links, joints


def _robot(body: str, head: str = "", name: str = "fz") -> str:
    return f'{head}<robot name="{name}">{body}</robot>'


def hostile_urdf(rng: random.Random, folder: Path) -> bytes:
    """A URDF whose structure attacks a reader: DTDs and entities, nesting, size, tree defects,
    encodings, odd names and numbers, meshes that are devices."""
    kind = rng.randrange(16)
    if kind < 6:
        text = _structure(rng, kind)
    elif kind < 11:
        text = _content(rng, kind, folder)
    else:
        text = _robot("".join(_chain(rng.randint(1, 4))))
    head = rng.choice(['<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-8"?>', ""])
    encoding = rng.choice(["utf-8", "utf-8", "utf-16", "utf-32", "latin-1", "utf-8-sig"])
    if encoding != "utf-8" and rng.random() < 0.8:
        head = f'<?xml version="1.0" encoding="{encoding.replace("-sig", "")}"?>'
    text = head + text
    data = text.encode(encoding, errors="replace")
    if rng.random() < 0.1:
        data = data[: rng.randrange(len(data))]
    return data


def _structure(rng: random.Random, kind: int) -> str:
    """Attacks on the document: hidden robots, entities, nesting, size, joints, tree defects."""
    links, joints = _chain(rng.randint(1, 4))
    big = rng.choice([150, 301, 400, 1000, 5000])
    if kind == 0:  # a robot hidden inside an entity (what urdfdom built before)
        hidden = _robot("".join(_chain(big))).replace("<", "&lt;").replace('"', "&quot;")
        text = _robot(links + joints + "&h;", f'<!DOCTYPE robot [<!ENTITY h "{hidden}">]>')
    elif kind == 1:  # external and parameter entities, entity expansion
        decl = rng.choice([
            '<!ENTITY h SYSTEM "file:///etc/passwd">', '<!ENTITY h SYSTEM "/dev/zero">',
            '<!ENTITY % p SYSTEM "http://127.0.0.1:9/x"> %p;',
            '<!ENTITY a "aaaaaaaaaa"><!ENTITY h "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">',
        ])  # fmt: skip
        text = _robot(links + joints.replace('name="j0"', 'name="&h;"'), f"<!DOCTYPE r [{decl}]>")
    elif kind == 2:  # deep nesting
        d = rng.choice([50, 70, 500, 5000, 100_000])
        text = _robot(links + joints + "<x>" * d + "</x>" * d)
    elif kind == 3:  # many elements
        text = _robot(links + joints + "<x/>" * rng.choice([1000, 250_000]))
    elif kind == 4:  # many movable joints: the model's memory
        text = _robot("".join(_chain(rng.choice([140, 160, 250, 299]))))
    elif kind == 5:  # tree defects
        defect = rng.choice([
            '<link name="l0"/>', '<link name="lone"/>', '<link/>',
            _JOINT.format(name="x", kind="fixed", parent="l1", child="l1", axis="0 0 1"),
            _JOINT.format(name="x", kind="fixed", parent="l1", child="l0", axis="0 0 1"),
            _JOINT.format(name="x", kind="fixed", parent="nope", child="l0", axis="0 0 1"),
            _JOINT.format(name="j0", kind="fixed", parent="l0", child="lz", axis="0 0 1"),
            '<joint name="y" type="revolute"><child link="l1"/></joint>',
            '<joint name="y"><parent link="l0"/><child link="l1"/></joint>',
        ])  # fmt: skip
        text = _robot(links + joints + defect)
    return text


def _content(rng: random.Random, kind: int, folder: Path) -> str:
    """Attacks in the content: numbers at the edges of floats, names, markup, sizes, meshes."""
    links, joints = _chain(rng.randint(1, 4))
    if kind == 6:  # axes and numbers at the edges of floats
        axis = rng.choice(["1e-200 1e-200 0", "5e-324 0 0", "0 0 2", "0 0 1e-7", "0 0 1e11",
                           "1e-6 0 0", "0 0 -0", "0 0 1 0", "nan 0 1"])  # fmt: skip
        links, joints = _chain(rng.randint(1, 3), axis)
        text = _robot(links + joints)
    elif kind == 7:  # names: character references, non-BMP, controls, markup
        name = rng.choice(["&#27;[2J", "&#x1F600;", "&#1;", "a&#10;b", "&lt;script&gt;", " j ",
                           "=cmd", "é", "\u202ex", "&#xFFFE;", "&#xD800;"])  # fmt: skip
        links, joints = _chain(2, names=[name, "j1"])
        text = _robot(links + joints, name=rng.choice(["fz", name]))
    elif kind == 8:  # comments, CDATA, processing instructions, namespaces
        extra = rng.choice(["<!-- <robot name='x'/> -->", "<![CDATA[<joint/>]]>",
                            "<?pi data?>", '<x:y xmlns:x="urn:x"/>'])  # fmt: skip
        text = _robot(links + extra + joints)
        if rng.random() < 0.3:
            text = text.replace("<robot ", '<robot xmlns="urn:robot" ', 1)
    elif kind == 9:  # a huge attribute
        text = _robot(links + joints.replace('name="j0"', f'name="{"n" * 2_000_000}"'))
    elif kind == 10:  # meshes that are devices, pipes, folders or missing
        fifo = folder / "pipe.stl"
        if not fifo.exists():
            os.mkfifo(fifo)
        mesh = rng.choice(["/dev/zero", str(fifo), str(folder), "missing.stl", "http://x/y.stl",
                           "package://nope/m.stl", f"file://{fifo}"])  # fmt: skip
        geometry = f'<geometry><mesh filename="{mesh}"/></geometry>'
        visual = f'<link name="l0"><visual>{geometry}</visual></link>'
        text = _robot(links.replace('<link name="l0"/>', visual) + joints)
    return text


def urdf_bytes_case(data: bytes, folder: Path, meshes: bool = False) -> str | None:
    """load_robot ends as a Robot (finite FK; with `meshes`, its geometry a model or our error)
    or RobotError."""
    from alts_pin.errors import RobotError
    from alts_pin.urdf import load_robot

    path = folder / "fz.urdf"
    path.write_bytes(data)
    try:
        robot = load_robot(str(path))
    except RobotError:
        return None
    if not np.isfinite(robot.position(robot.neutral())).all():
        return "a loaded robot with a non-finite end-effector position"
    if meshes:
        try:
            robot.visual_model  # noqa: B018 - loading the meshes is the test
        except RobotError:
            pass
    return None


# ---- the public API -------------------------------------------------------------------------
def _pool(folder: Path) -> list[object]:
    fifo = folder / "api.fifo"
    if not fifo.exists():
        os.mkfifo(fifo)
    return [
        None, 0, -1, 3, 5, 2**70, 1.5, math.nan, math.inf, -0.0, 1e308, 1e-320, True, "", "abc",
        "scara", "ur5", "/dev/zero", "/dev/full", str(fifo), str(folder), "x\0y", b"scara",
        str(folder / "new.json"), [], [0], [0.1, 0.2, 0.0], [0, 0, 0, 0], [[0, 0, 0]], ["a"], {},
        {"q1": 0.1}, (1.5, [0.1, 0.1, 0.0]), [(1.5, [0.1, 0.1, 0.0])], [(1.5,)], np.zeros(3),
        np.zeros((2, 3)), np.array(["a"]), np.float64(2.0), np.int64(4), object(), print,
        np.random.default_rng(0), 3j, ("robot",), "robot", ["grid", "nope"], Path("/dev/null"),
        (np.array([0.0, 1.0]), np.zeros((2, 3))),
    ]  # fmt: skip


_CALLS = (
    "load_robot", "make_task", "paper_task", "plan", "from_json", "to_json", "from_dict",
    "static_html", "write_html", "robot_of", "write_csv", "write_trajectory", "read_csv",
)  # fmt: skip


def api_call(rng: random.Random, folder: Path, base: dict) -> tuple[str, dict]:
    """A call of the public API with one to three arguments replaced by odd values."""
    pool = _pool(folder)
    name = rng.choice(_CALLS)
    kw = dict(base["args"][name])
    for key in rng.sample(sorted(kw), min(len(kw), rng.randint(1, 3))):
        kw[key] = rng.choice(pool)
    return name, kw


def api_case(name: str, kw: dict, base: dict) -> str | None:
    """The call ends as a value or our own error (`AltsPinError`)."""
    from alts_pin.errors import AltsPinError

    try:
        base["call"][name](**kw)
    except AltsPinError:
        return None
    return None


def api_base(folder: Path) -> dict:
    """Valid arguments of each call (the fuzzer replaces some) and the calls themselves."""
    import alts_pin as ap
    from alts_pin import demo, export, viz

    robot = ap.load_robot("scara")
    task = ap.paper_task(robot)
    res = ap.plan(task, "ilwr-exact")
    good = folder / "good.json"
    res.to_json(good)
    csv_path = export.write_csv(res, folder / "good.csv")
    args = {
        "load_robot": {"name_or_path": "scara", "frame": None, "package_dirs": None},
        "make_task": {"robot": robot, "start": [0, 0, 0], "goal": [0.5, 0.5, 0.0],
                      "vias": [(1.5, [0.2, 0.3, 0.0])], "joints": ["q1", "q2", "q3"],
                      "duration": 5.0, "dt": 0.01, "rng": None, "cartesian": None,
                      "q_fixed": None, "seed": None},
        "paper_task": {"robot": robot, "via": 1.5, "two_via": False, "rng": None,
                       "duration": 5.0, "dt": 0.01},
        "plan": {"task": task, "method": "ilwr-exact", "seed": 0, "demo": None,
                 "acceleration_limit": None, "via_tolerance": (1e-3, 1.0), "progress": None,
                 "profile": None, "basis": 10},
        "from_json": {"path": good},
        "to_json": {"path": folder / "out.json"},
        "from_dict": {"d": res.to_dict()},
        "static_html": {"result": res, "robot": robot, "time": None, "hide": ()},
        "write_html": {"result": res, "path": folder / "p.html", "robot": robot, "time": 1.0},
        "robot_of": {"result": res, "package_dirs": None},
        "write_csv": {"result": res, "path": folder / "o.csv"},
        "write_trajectory": {"result": res, "path": folder / "o.yaml", "rate": None,
                             "points": None, "frame_id": "", "stamp": 0.0},
        "read_csv": {"path": csv_path, "joints": ["q1", "q2", "q3"], "duration": 5.0,
                     "exact_time": False},
    }  # fmt: skip
    call = {
        "load_robot": ap.load_robot, "make_task": ap.make_task, "paper_task": ap.paper_task,
        "plan": ap.plan, "from_json": ap.Result.from_json, "to_json": res.to_json,
        "from_dict": ap.Result.from_dict, "static_html": viz.static_html,
        "write_html": viz.write_html, "robot_of": viz.robot_of, "write_csv": export.write_csv,
        "write_trajectory": export.write_trajectory, "read_csv": demo.read_csv,
    }  # fmt: skip
    return {"args": args, "call": call, "result": res}


# ---- result files of any JSON shape ---------------------------------------------------------
def json_shape(rng: random.Random, valid: dict) -> str:
    """A result file: the valid one with a field replaced by an odd JSON value, or raw text."""
    odd = [None, True, -1, 0, 10**30, 1e308, "x", [], {}, [[[]]], [1] * 20_002, "\u001b[2J",
           "\udc80", [None] * 3, {"a": 1}, -0.0]  # fmt: skip
    if rng.random() < 0.25:
        return rng.choice([
            "[" * 100_000, '{"a":' * 50_000, "9" * 5000, "NaN", '{"t": 1e400}', "", "\ufeff{}",
            "[" + ",".join(["{}"] * 100_000) + "]", '"' + "\\ud800" * 10 + '"',
        ])  # fmt: skip
    d = json.loads(json.dumps(valid))
    node, parent, key = d, None, None
    for _ in range(rng.randint(1, 3)):
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            break
        parent, key = node, rng.choice(keys)
        if not isinstance(node[key], dict | list) or rng.random() < 0.4:
            break
        node = node[key]
    if parent is not None:
        parent[key] = rng.choice(odd)
    text = json.dumps(d)
    return text.replace("9", "9" * 5000, 1) if rng.random() < 0.05 else text


def json_case(text: str, folder: Path) -> str | None:
    """Result.from_json ends as a Result or ResultError; the path is refused or read, bounded."""
    from alts_pin.errors import ResultError
    from alts_pin.result import Result

    path = folder / "shape.json"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        Result.from_json(path)
    except ResultError:
        return None
    return None


# ---- joint names against the exports --------------------------------------------------------
_PIECES = ["=", "+", "-", "@", "'", '"', ",", "\n", "\r", "\t", " ", "#", "\x1b[2J", "\x85",
           "\u2028", "\ufeff", "\U0001f600", "é", "yes", "null", "1e3", "~", "t", "time", "", ":",
           "- ", "{", "[", "&", "*", "!", "|", ">", "%", "\x00", "\x7f", "q1"]  # fmt: skip


def joint_names(rng: random.Random, count: int) -> list[str]:
    names: list[str] = []
    while len(names) < count:
        name = "".join(rng.choice(_PIECES) for _ in range(rng.randint(1, 4)))
        if name.strip() and name not in names and all(n.strip() != name.strip() for n in names):
            names.append(name)
    return names


def names_case(names: list[str], result, folder: Path) -> str | None:
    """CSV (read back by --demo's reader and the csv module) and the JointTrajectory (through
    yaml.safe_load and json) hold every name and every number exactly."""
    import yaml

    from alts_pin import demo, export

    result = dataclasses.replace(result, joint_names=names)
    text = export.csv_text(result)
    header = next(csv.reader(io.StringIO(text, newline="")))
    if [export.csv_name(c) for c in header[1 : 1 + len(names)]] != names:
        return f"CSV header {header[:4]!r} does not read back as {names!r}"
    path = folder / "names.csv"
    path.write_text(text, encoding="utf-8", newline="")
    back = demo.read_csv(path, joints=names, duration=float(result.t[-1]))
    if not np.array_equal(back.q, result.q):
        return "the CSV's positions do not read back bit for bit through read_csv"
    msg = export.joint_trajectory(result, export.thin(result, points=5))
    for fmt in ("yaml", "json"):
        out = export.trajectory_text(msg, fmt)
        if yaml.safe_load(out) != msg or (fmt == "json" and json.loads(out) != msg):
            return f"the {fmt} trajectory does not read back as written"
    return None
