"""Issue 22 §1 and §4, one URDF document: the checks and Pinocchio read the same text, hostile
structure is refused in one line before anything large is built, axes that underflow are refused
and the others normalised (alts_pin/urdfdoc.py). Crashes and memory blow-ups run in a process of
their own (tests/_cli.py, with a memory cap)."""

import time

import numpy as np
import pytest
from _cli import assert_one_line, run_cli

import alts_pin as ap
from alts_pin.urdfgen import planar_urdf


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
    proc = run_cli("plan", "--urdf", str(urdf), "--start", "0", "--goal", "1", memory_gb=1.5)
    assert_one_line(proc, 1, "has a DOCTYPE (DTD): a URDF is plain XML")  # no SIGSEGV (-11)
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
    proc = run_cli("plan", "--urdf", urdf, "--start", "0", "--goal", "1", memory_gb=1.0)
    assert_one_line(proc, 1, "250 movable degrees of freedom: Pinocchio's model data alone")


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
