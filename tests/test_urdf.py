"""Chains read from URDF: the shipped file against its TOML twin, and each malformed case.

Reference: ``examples/three_link.toml`` writes out by hand the numbers that
``examples/three_link.urdf`` holds (masses, ``izz``, joint offsets, inertial origins);
the malformed files are the shipped one with one element changed, each refused with an
input error that names the joint (or link) at fault, in Python and on the command line
(exit code 2).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from ecd_opt.cli.main import main
from ecd_opt.config.core import Config, load_config
from ecd_opt.errors import InputError
from ecd_opt.params import ArmParams, ChainParams
from ecd_opt.urdf import read_urdf

pytest.importorskip("yourdfpy")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
URDF = EXAMPLES / "three_link.urdf"
JOINTS = ["shoulder", "elbow", "wrist"]
TEXT = URDF.read_text()


def variant(tmp_path: Path, *changes: tuple[str, str], name: str = "arm.urdf") -> Path:
    """The shipped URDF with each ``(old, new)`` text replaced (each ``old`` occurs once)."""
    text = TEXT
    for old, new in changes:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_urdf_loads_to_its_toml_twin():
    twin = load_config(EXAMPLES / "three_link.toml").arm
    got = read_urdf(URDF, JOINTS, "tool")
    assert isinstance(twin, ChainParams) and got == twin
    assert np.array_equal(got.to_vector(), twin.to_vector())
    assert read_urdf(URDF, JOINTS) == twin  # the one link fixed to the hand
    assert read_urdf(URDF, JOINTS, 0.35) == twin  # an explicit length
    assert read_urdf(URDF, JOINTS, H=2.0, g=3.7) == ChainParams(twin.links, H=2.0, g=3.7)


def test_config_urdf_path_is_relative_to_the_toml_folder(tmp_path, monkeypatch):
    sub = tmp_path / "robot"
    sub.mkdir()
    shutil.copy(URDF, sub / "three_link.urdf")
    toml = sub / "c.toml"
    toml.write_text('[arm]\nurdf = "three_link.urdf"\njoints = ["shoulder", "elbow", "wrist"]\n'
                    'tip = "tool"\ng = 9.81\n')
    monkeypatch.chdir(tmp_path)  # not the TOML's folder
    cfg = load_config(toml)
    assert cfg.arm == load_config(EXAMPLES / "three_link.toml").arm and cfg.n_links == 3
    assert Config.from_dict(cfg.to_dict()) == cfg  # stored as numbers: no file needed


def test_two_joints_give_the_two_link_arm(tmp_path):
    """The shipped file without its hand, ended at the wrist: exactly an ArmParams."""
    start, end = TEXT.index('  <link name="hand">'), TEXT.index('  <!-- the tip')
    text = TEXT[:start] + TEXT[end:]
    start, end = text.index('  <joint name="wrist"'), text.index("</robot>")
    text = (text[:start] + '  <joint name="tool_joint" type="fixed"><parent link="forearm"/>'
            '<child link="tool"/><origin xyz="0.5 0 0"/></joint>\n' + text[end:])
    (tmp_path / "two.urdf").write_text(text)
    cfg = Config.from_dict({"arm": {"urdf": str(tmp_path / "two.urdf"),
                                    "joints": ["shoulder", "elbow"]}})
    assert cfg.arm == ArmParams(m1=2.0, m2=1.5, I1=0.06, I2=0.03125, l1=0.6, l2=0.5, lc1=0.3,
                                lc2=0.25)
    with pytest.raises(InputError, match="'wrist' branches off link 'forearm'"):
        read_urdf(URDF, ["shoulder", "elbow"], 0.5)  # the hand would be left out


def test_minus_z_axes_and_rotated_origins_give_the_same_parameters(tmp_path):
    """An axis along -z flips the angle's sign, a yaw of the origin offsets it: the
    parameters are the same."""
    flipped = variant(tmp_path, ('<origin xyz="0.6 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>',
                                 '<origin xyz="0.6 0 0" rpy="0 0 0.7"/>\n    <axis xyz="0 0 -1"/>'))
    assert read_urdf(flipped, JOINTS, "tool") == read_urdf(URDF, JOINTS, "tool")


def test_a_massless_frame_off_a_link_is_not_a_branch(tmp_path):
    path = variant(tmp_path, ('  <link name="tool"/>',
                              '  <link name="tool"/>\n  <link name="camera"/>\n'
                              '  <joint name="camera_mount" type="fixed"><parent link="forearm"/>'
                              '<child link="camera"/><origin xyz="0.1 0.05 0.2"/></joint>'))
    assert read_urdf(path, JOINTS, "tool") == read_urdf(URDF, JOINTS, "tool")


def massive(name: str, mass: float) -> str:
    """A link with an inertial of ``mass``."""
    return (f'<link name="{name}"><inertial><mass value="{mass}"/><inertia ixx="1e-4" ixy="0" '
            'ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>')


#: (case, [(old, new) replacements], joints, tip, the names the message must contain)
MALFORMED = [
    ("prismatic", [('<joint name="elbow" type="revolute">',
                    '<joint name="elbow" type="prismatic">')], JOINTS, "tool", ["'elbow'"]),
    ("floating", [('<joint name="wrist" type="continuous">',
                   '<joint name="wrist" type="floating">')], JOINTS, "tool", ["'wrist'"]),
    ("planar", [('<joint name="wrist" type="continuous">',
                 '<joint name="wrist" type="planar">')], JOINTS, "tool", ["'wrist'"]),
    ("axis-out-of-plane", [('<origin xyz="0.5 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>',
                            '<origin xyz="0.5 0 0" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>')],
     JOINTS, "tool", ["'wrist'", "axis"]),
    ("axis-tilted", [('<origin xyz="0.6 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>',
                      '<origin xyz="0.6 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0.1 1"/>')],
     JOINTS, "tool", ["'elbow'", "axis"]),
    ("origin-out-of-plane", [('<origin xyz="0.5 0 0" rpy="0 0 0"/>',
                              '<origin xyz="0.5 0 0.02" rpy="0 0 0"/>')], JOINTS, "tool",
     ["'wrist'", "plane"]),
    ("origin-rolled", [('<origin xyz="0.5 0 0" rpy="0 0 0"/>',
                        '<origin xyz="0.5 0 0" rpy="0.1 0 0"/>')], JOINTS, "tool",
     ["'wrist'", "rotates"]),
    ("branch-revolute", [('  <link name="tool"/>',
                          '  <link name="tool"/>\n' + massive("finger", 0.1) +
                          '\n  <joint name="finger_joint" type="revolute">'
                          '<parent link="forearm"/><child link="finger"/><axis xyz="0 0 1"/>'
                          '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')],
     JOINTS, "tool", ["'finger_joint'", "branches", "'forearm'"]),
    ("branch-fixed-mass", [('  <link name="tool"/>',
                            '  <link name="tool"/>\n' + massive("motor", 0.4) +
                            '\n  <joint name="motor_mount" type="fixed">'
                            '<parent link="upper_arm"/><child link="motor"/></joint>')],
     JOINTS, "tool", ["'motor_mount'", "branches"]),
    ("missing-inertial", [("""  <link name="hand">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>""", '  <link name="hand">')], JOINTS, "tool", ["'hand'", "'wrist'", "inertial"]),
    ("missing-inertia", [('<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03125" iyz="0" '
                          'izz="0.03125"/>', '')], JOINTS, "tool", ["'forearm'", "'elbow'"]),
    ("com-off-axis", [('<origin xyz="0.25 0 0" rpy="0 0 0"/>\n      <mass value="1.5"/>',
                       '<origin xyz="0.25 0.01 0" rpy="0 0 0"/>\n      <mass value="1.5"/>')],
     JOINTS, "tool", ["'forearm'", "'elbow'", "off the link axis"]),
    ("com-beyond-the-link", [('<origin xyz="0.15 0 0" rpy="0 0 0"/>\n      <mass value="0.8"/>',
                              '<origin xyz="0.4 0 0" rpy="0 0 0"/>\n      <mass value="0.8"/>')],
     JOINTS, "tool", ["'hand'", "'wrist'", "lc"]),
    ("not-serial", [], ["shoulder", "wrist", "elbow"], "tool", ["'wrist'", "serial"]),
    ("unknown-joint", [], ["shoulder", "elbo", "wrist"], "tool", ["'elbo'", "'elbow'"]),
    ("moving-base", [], ["elbow", "wrist"], "tool", ["'shoulder'", "base"]),
    ("tip-with-mass", [('  <link name="tool"/>', "  " + massive("tool", 0.2))], JOINTS, "tool",
     ["'tool'"]),
    ("tip-not-fixed-to-the-last", [], JOINTS, "forearm", ["'forearm'", "tip"]),
    ("no-tip", [('<joint name="tool_joint" type="fixed">\n    <parent link="hand"/>',
                 '<joint name="tool_joint" type="fixed">\n    <parent link="base_link"/>')],
     JOINTS, None, ["'hand'", "'wrist'", "tip"]),
]


@pytest.mark.parametrize("case, changes, joints, tip, names", MALFORMED,
                         ids=[m[0] for m in MALFORMED])
def test_malformed_urdf_is_an_input_error_naming_the_joint(tmp_path, case, changes, joints,
                                                           tip, names):
    path = variant(tmp_path, *changes)
    with pytest.raises(InputError) as err:
        read_urdf(path, joints, tip)
    for name in names:
        assert name in str(err.value), (name, str(err.value))


@pytest.mark.parametrize("case, changes, joints, tip, names", MALFORMED[::3],
                         ids=[m[0] for m in MALFORMED[::3]])
def test_malformed_urdf_exits_2_naming_the_joint(tmp_path, capsys, case, changes, joints, tip,
                                                 names):
    variant(tmp_path, *changes)
    tip_line = "" if tip is None else f'tip = "{tip}"\n'
    (tmp_path / "c.toml").write_text(f'[arm]\nurdf = "arm.urdf"\njoints = {joints!r}\n'
                                     f"{tip_line}".replace("'", '"'))
    assert main(["gamma", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ecd-opt gamma: error: ")
    for name in names:
        assert name in err, (name, err)


def test_unreadable_files_and_bad_arguments(tmp_path):
    (tmp_path / "bad.urdf").write_text("<robot><link")
    with pytest.raises(InputError, match="not a readable URDF"):
        read_urdf(tmp_path / "bad.urdf", JOINTS)
    with pytest.raises(InputError, match="is not a file"):
        read_urdf(tmp_path / "missing.urdf", JOINTS)
    with pytest.raises(InputError, match="arm.joints must name 2 to 6"):
        read_urdf(URDF, ["shoulder"])
    with pytest.raises(InputError, match="arm.joints must be a list"):
        read_urdf(URDF, "shoulder")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="twice"):
        read_urdf(URDF, ["shoulder", "shoulder"])
    with pytest.raises(InputError, match="arm.tip"):
        read_urdf(URDF, JOINTS, -1.0)
    with pytest.raises(InputError, match="arm.tip: no link"):
        read_urdf(URDF, JOINTS, "gripper")


def test_without_yourdfpy_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "yourdfpy", None)  # import yourdfpy raises ImportError
    with pytest.raises(InputError, match=r'pip install "ecd-opt\[urdf\]"'):
        read_urdf(URDF, JOINTS)
