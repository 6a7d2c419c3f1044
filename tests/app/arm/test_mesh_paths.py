"""Meshes are read only inside the robot's package folders (issue 28, security 2), chains
of any length and joint loops give clear errors, and meshes are size-checked before reading.

The independent truth for the generated cases is the file system itself: wherever a
reference leads, the file returned must lie, after ``os.path.realpath``, inside a root, and
the planted secret outside is never returned.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from types import SimpleNamespace

import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.arm import meshes
from app.arm.kinematics import MAX_CHAIN_JOINTS
from app.arm.mesh_paths import MAX_MESH_BYTES, MeshOutsideError, resolve_mesh
from app.arm.meshes import visual_robot
from app.arm.spec import ArmSpec
from app.studio.actions.robot import Robots
from app.studio.robot_files import robots_dir


def arm_text(mesh: str, n: int = 1) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(1, n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for i in range(1, n + 1))
    return (f'<robot name="arm"><link name="l0"><visual><geometry><mesh filename="{mesh}"/>'
            f"</geometry></visual></link>{links}{joints}</robot>")


@pytest.fixture
def tree(tmp_path) -> SimpleNamespace:
    """``ws/pkg`` (a ROS package with a mesh, a link to it and a link out), ``secret/``."""
    pkg = tmp_path / "ws" / "pkg"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(pkg / "meshes" / "box.stl")
    secret = tmp_path / "secret"
    secret.mkdir()
    trimesh.creation.icosphere(radius=0.05).export(secret / "outside.stl")
    (pkg / "meshes" / "out.stl").symlink_to(secret / "outside.stl")
    (pkg / "meshes" / "in.stl").symlink_to(pkg / "meshes" / "box.stl")
    (pkg / "meshes" / "loop.stl").symlink_to(pkg / "meshes" / "loop.stl")
    return SimpleNamespace(root=tmp_path, pkg=pkg, urdf_dir=pkg / "urdf", secret=secret)


def write_urdf(folder: Path, mesh: str, name: str = "arm.urdf", n: int = 1) -> Path:
    path = folder / name
    path.write_text(arm_text(mesh, n))
    return path


@pytest.mark.parametrize("reference", [
    "package://pkg/../../secret/outside.stl",
    "package://pkg/meshes/../../../secret/outside.stl",
    "package://pkg/meshes/out.stl",  # a link out of the package
    "../../../secret/outside.stl",
    "{secret}/outside.stl",
    "file://{secret}/outside.stl",
])
def test_a_mesh_outside_the_package_refuses_the_robot_naming_it(tree, reference):
    reference = reference.format(secret=tree.secret)
    urdf = write_urdf(tree.urdf_dir, reference)
    with pytest.raises(ValueError, match="outside the robot's package folders") as refused:
        ArmSpec(urdf).load()
    assert reference in str(refused.value) and "\n" not in str(refused.value)
    with pytest.raises(MeshOutsideError):
        visual_robot(urdf)


def test_a_package_named_dot_dot_is_refused_with_the_package_path(tree, tmp_path):
    reference = "package://../../../../etc/passwd"
    urdf = write_urdf(tree.urdf_dir, reference)
    with pytest.raises(ValueError, match="names no package") as refused:
        ArmSpec(urdf, package_paths=(tree.pkg / "meshes",)).load()
    assert reference in str(refused.value)


@pytest.mark.parametrize("reference", ["package://pkg/meshes/box.stl", "../meshes/box.stl",
                                       "package://pkg/meshes/in.stl", "{pkg}/meshes/box.stl",
                                       "file://{pkg}/meshes/box.stl"])
def test_meshes_inside_the_package_are_shown(tree, reference):
    urdf = write_urdf(tree.urdf_dir, reference.format(pkg=tree.pkg))
    ArmSpec(urdf).load()
    assert visual_robot(urdf).replaced == []


def test_a_missing_mesh_or_a_link_loop_is_replaced_not_refused(tree):
    for reference in ("package://pkg/meshes/gone.stl", "package://pkg/meshes/loop.stl"):
        urdf = write_urdf(tree.urdf_dir, reference)
        ArmSpec(urdf).load()
        assert len(visual_robot(urdf).replaced) == 1


def test_a_huge_sparse_mesh_is_not_read(tree, monkeypatch):
    huge = tree.pkg / "meshes" / "huge.stl"
    with open(huge, "wb") as f:
        f.truncate(2**30)  # 1 GiB, sparse: no disk
    monkeypatch.setattr(meshes.trimesh, "load",
                        lambda *a, **k: pytest.fail(f"read a {MAX_MESH_BYTES}+ byte mesh"))
    urdf = write_urdf(tree.urdf_dir, "package://pkg/meshes/huge.stl")
    assert visual_robot(urdf).replaced == ["l0: package://pkg/meshes/huge.stl (a sphere)"]


SEGMENTS = st.lists(st.sampled_from(["..", ".", "meshes", "box.stl", "out.stl", "in.stl",
                                     "loop.stl", "pkg", "secret", "outside.stl", "urdf"]),
                    min_size=1, max_size=7).map("/".join)


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(prefix=st.sampled_from(["package://pkg/", "", "file://{root}/", "{root}/",
                               "package://ws/", "package://meshes/"]),
       rest=SEGMENTS, confined=st.booleans())
def test_no_reference_reaches_a_file_outside_its_roots(tree, prefix, rest, confined):
    reference = prefix.format(root=tree.root) + rest
    confine = tree.pkg if confined else None
    try:
        found = resolve_mesh(reference, tree.urdf_dir, (), confine)
    except MeshOutsideError as refused:
        assert reference in str(refused)
        return
    if found is None:
        return
    real = os.path.realpath(found)
    assert not real.startswith(os.path.realpath(tree.secret))
    allowed = tree.pkg if confined else tree.root / "ws"  # the package, or a folder above
    assert real.startswith(os.path.realpath(allowed) + os.sep)


def upload(tmp_path, files: dict[str, bytes]):
    told = []
    ctx = SimpleNamespace(notify=lambda client, title, body, error=False: told.append(
        (title, body)), arm=SimpleNamespace(path=None, is_miniarm=True))
    view = SimpleNamespace(show_robots=lambda *a: None)
    robots = Robots(ctx, view, tmp_path / "data", switch=None)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    robots.upload("pkg.zip", buffer.getvalue())
    return told, robots


@pytest.mark.parametrize("reference", ["file://{secret}/outside.stl", "{secret}/outside.stl",
                                       "package://pkg/../../../../../{secret}/outside.stl",
                                       "../../../../{secret}/outside.stl"])
def test_an_uploaded_robot_naming_an_outside_file_is_refused_and_not_kept(tree, tmp_path,
                                                                           reference):
    reference = reference.format(secret=str(tree.secret).lstrip("/") if "../" in reference
                                 else tree.secret)
    told, robots = upload(tmp_path, {"pkg/urdf/arm.urdf": arm_text(reference).encode()})
    assert told[-1][0] == "Robot refused" and reference in told[-1][1], told
    assert robots.choices() == ["MiniARM (built in)"]
    assert list(robots_dir(tmp_path / "data").iterdir()) == []


def test_an_uploaded_robot_looks_for_its_packages_only_in_its_own_folder(tree, tmp_path,
                                                                         monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tree.root / "ws"))  # has a "pkg" with a mesh
    told, robots = upload(tmp_path, {"arm/urdf/arm.urdf":
                                     arm_text("package://pkg/meshes/box.stl").encode()})
    assert told[-1][0] == "Robot kept", told
    kept = robots.uploaded(robots_dir(tmp_path / "data") / robots.choices()[1])
    assert kept.mesh_folder == robots_dir(tmp_path / "data") / "pkg"
    assert visual_robot(kept.urdf, confine=kept.mesh_folder).replaced != []  # not ws/pkg's


def test_a_two_thousand_joint_chain_is_refused_everywhere_without_a_traceback(tree, tmp_path):
    urdf = write_urdf(tree.urdf_dir, "package://pkg/meshes/box.stl", n=2000)
    with pytest.raises(ValueError, match=f"2,000 moving joints; at most {MAX_CHAIN_JOINTS}"):
        ArmSpec(urdf).load()
    told, robots = upload(tmp_path, {"long/arm.urdf": urdf.read_bytes()})
    assert told[-1][0] == "Robot refused" and "2,000 moving joints" in told[-1][1]
    assert robots.choices() == ["MiniARM (built in)"]  # not kept


def test_a_chain_at_the_limit_loads(tree):
    urdf = write_urdf(tree.urdf_dir, "package://pkg/meshes/box.stl", n=MAX_CHAIN_JOINTS)
    assert ArmSpec(urdf).load().n_joints == MAX_CHAIN_JOINTS


def test_a_joint_loop_is_refused_naming_it(tmp_path):
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    path = tmp_path / "loop.urdf"
    path.write_text(f'<robot name="loop"><link name="a"/><link name="b"/>'
                    f'<joint name="ab" type="revolute"><parent link="a"/><child link="b"/>'
                    f'<axis xyz="0 0 1"/>{limit}</joint>'
                    f'<joint name="ba" type="revolute"><parent link="b"/><child link="a"/>'
                    f'<axis xyz="0 0 1"/>{limit}</joint></robot>')
    with pytest.raises(ValueError, match=r"the joints 'ab', 'ba' form a loop"):
        ArmSpec(path).load()


def test_a_huge_urdf_is_not_read(tmp_path):
    path = tmp_path / "huge.urdf"
    with open(path, "wb") as f:
        f.truncate(2**30)
    with pytest.raises(ValueError, match="URDF .* MiB; the limit is 16 MiB"):
        ArmSpec(path).load()
