"""The MiniARM description robot/miniarm.urdf: a desk-sized 7-DOF arm that yourdfpy loads."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yourdfpy

from app.arm.kinematics import Arm
from app.resources import miniarm_urdf, sample_path
from ngpca.io import load_demo

URDF_PATH = miniarm_urdf()


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(URDF_PATH))


@pytest.fixture(scope="module")
def xml_root() -> ET.Element:
    return ET.parse(URDF_PATH).getroot()


def test_the_urdf_parses_and_validates(urdf):
    assert urdf.validate(), urdf.errors
    assert urdf.base_link == "base_link"


def test_the_elbow_bends_one_way_and_never_straight(urdf):
    elbow = urdf.joint_map["joint4"].limit
    assert 0.0 < elbow.lower < np.radians(10) and elbow.upper > np.radians(120)


def test_exactly_seven_revolute_joints_with_limits(urdf):
    actuated = urdf.actuated_joints
    assert len(actuated) == 7
    for joint in actuated:
        assert joint.type == "revolute"
        assert joint.limit is not None
        assert np.isfinite([joint.limit.lower, joint.limit.upper]).all()
        assert -np.pi <= joint.limit.lower < joint.limit.upper <= np.pi
        assert joint.limit.upper - joint.limit.lower >= np.radians(120)
        assert joint.limit.effort > 0 and joint.limit.velocity > 0
        assert np.isclose(np.linalg.norm(joint.axis), 1.0)


def test_the_joints_form_one_serial_chain_ending_at_ee_link(urdf):
    joints = {j.child: j for j in urdf.robot.joints}
    chain, link = [], "ee_link"
    while link != urdf.base_link:
        chain.append(joints[link])
        link = joints[link].parent
    chain.reverse()
    assert len(chain) == len(urdf.robot.joints) == 8
    assert [j.name for j in chain if j.type == "revolute"] == urdf.actuated_joint_names
    assert chain[-1].type == "fixed" and chain[-1].child == "ee_link"


def test_every_link_has_a_physical_inertia(urdf):
    for link in urdf.robot.links:
        inertial = link.inertial
        assert inertial is not None, link.name
        assert inertial.mass > 0
        eig = np.linalg.eigvalsh(inertial.inertia)
        assert (eig > 0).all(), link.name
        a, b, c = eig
        assert a + b >= c and a + c >= b and b + c >= a, link.name  # triangle inequality


def test_visuals_are_coloured_primitives(urdf, xml_root):
    defined = {m.get("name") for m in xml_root.findall("material")}
    visuals = xml_root.findall("link/visual")
    assert len(visuals) >= 8
    for visual in visuals:
        kind = visual.find("geometry")[0].tag
        assert kind in {"box", "cylinder", "sphere"}
        assert visual.find("material").get("name") in defined
    for collision in xml_root.findall("link/collision"):
        assert collision.find("geometry")[0].tag in {"box", "cylinder", "sphere"}
    colours = {tuple(g.visual.face_colors[0]) for g in urdf.scene.geometry.values()}
    assert len(colours) >= 3  # the scene viser renders carries the material colours


def test_base_at_the_origin_pointing_up_with_a_desk_sized_reach(urdf):
    urdf.update_cfg(np.zeros(7))
    assert np.allclose(urdf.get_transform("base_link", "base_link"), np.eye(4))
    shoulder = urdf.get_transform("link2", "base_link")[:3, 3]
    tip = urdf.get_transform("ee_link", "base_link")[:3, 3]
    assert np.allclose(tip[:2], 0.0) and tip[2] > shoulder[2] > 0.0  # zero pose: straight up
    reach = np.linalg.norm(tip - shoulder)
    assert 0.40 <= reach <= 0.50


@pytest.mark.parametrize("shape", ["square", "circle", "figure_eight"])
def test_the_shipped_samples_lie_in_the_reachable_workspace(shape):
    _, X = load_demo(sample_path(shape))
    assert Arm.load().reachable(X).all()
