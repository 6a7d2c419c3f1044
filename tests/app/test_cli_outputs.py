"""No subcommand's output overwrites one of its inputs (issue 28, security 3-4).

Every pair of an output and an input across the subcommands (the model, the
demonstrations, the URDF and its meshes), reached the plain way, through a symbolic link,
through ``..`` and through a hard link: exit 2, one clear line naming both, and the input's
bytes unchanged. The truth is the input file's content before and after.
"""

from __future__ import annotations

import itertools
import os
import shutil
from pathlib import Path

import pytest

from app import cli
from app.cli import main
from app.resources import miniarm_urdf, sample_path
from ngpca.io import load_demo
from ngpca.sequence import fit_sequence

MESH = "meshes/base.stl"


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """A model, two demonstrations, a URDF (the MiniARM's, with a mesh on its base)."""
    root = tmp_path_factory.mktemp("inputs")
    _, X = load_demo(sample_path("square"))
    model = fit_sequence(X, n_units=4, n_iter=300)
    model.save(root / "model.npz")
    shutil.copy(sample_path("square"), root / "demo1.csv")
    shutil.copy(sample_path("circle"), root / "demo2.csv")
    (root / "meshes").mkdir()
    import trimesh

    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(root / MESH)
    text = miniarm_urdf().read_text()
    first_link = text.index(">", text.index("<link ")) + 1
    mesh = f'<visual><geometry><mesh filename="{MESH}"/></geometry></visual>'
    (root / "arm.urdf").write_text(text[:first_link] + mesh + text[first_link:])
    return {"model": root / "model.npz", "demo1": root / "demo1.csv",
            "demo2": root / "demo2.csv", "urdf": root / "arm.urdf", "mesh": root / MESH}


def command(name: str, files: dict[str, Path], output: Path) -> list[str]:
    """The subcommand ``name`` reading ``files`` and writing ``output`` (experiments write
    into the output's folder, under their own name)."""
    arm = ["--urdf", str(files["urdf"])]
    return {
        "train": ["train", str(files["demo1"]), str(files["demo2"]), "-o", str(output)],
        "reproduce": ["reproduce", str(files["model"]), "--steps", "3", "--start", "0.2,0,0.2",
                      "-o", str(output)],
        "reproduce --through-arm": ["reproduce", str(files["model"]), "--steps", "3",
                                    "--start", "0.2,0,0.2", "--through-arm", *arm,
                                    "-o", str(output)],
        "export": ["export", str(files["model"]), "-o", str(output)],
        "export --float32": ["export", str(files["model"]), "--float32", "-o", str(output)],
        "experiment ddr": ["experiment", "ddr", "--quick", "--demo", str(files["demo1"]), *arm,
                           "--out", str(output.parent)],
        "experiment kinematics": ["experiment", "kinematics", "--quick", *arm,
                                  "--out", str(output.parent)],
    }[name]


INPUTS = {  # what each subcommand reads
    "train": ["demo1", "demo2"],
    "reproduce": ["model"],
    "reproduce --through-arm": ["model", "urdf", "mesh"],
    "export": ["model"],
    "export --float32": ["model"],
    "experiment ddr": ["demo1", "urdf", "mesh"],
    "experiment kinematics": ["urdf", "mesh"],
}
WAYS = ["the same path", "a link to it", "a path through ..", "a hard link"]
CASES = [(sub, role, way) for sub, roles in INPUTS.items()
         for role, way in itertools.product(roles, WAYS)
         # an experiment names its outputs itself: the same path is an input placed there
         # (a mesh is found through its URDF, so it cannot be placed there)
         if not (sub.startswith("experiment") and role == "mesh"
                 and way in ("the same path", "a path through .."))]


def output_onto(target: Path, way: str, folder: Path, name: str) -> Path:
    """An output path that reaches ``target`` the given ``way`` (made in ``folder``)."""
    if way == "the same path":
        return target
    if way == "a path through ..":
        return target.parent / "meshes" / ".." / "." / target.name
    out = folder / name
    if way == "a link to it":
        out.symlink_to(target)
    else:
        os.link(target, out)
    return out


@pytest.mark.parametrize(("sub", "role", "way"), CASES)
def test_no_output_overwrites_an_input(files, tmp_path, capsys, monkeypatch, sub, role, way):
    for work in ("fit_motions", "rollout", "reproduce_through_arm", "write_header"):
        monkeypatch.setattr(cli, work, lambda *a, **k: pytest.fail("worked before checking"))
    mine = dict(files)
    folder = tmp_path / "results"
    folder.mkdir()
    if sub.startswith("experiment"):
        written = f"{sub.split()[1]}.csv"
        if way in ("the same path", "a path through .."):  # the input lies where it writes
            shutil.copy(files[role], folder / written)
            (folder / "meshes").mkdir()
            mine[role] = folder / written
            output = folder / written
        else:
            output = output_onto(files[role], way, folder, written)
    else:
        output = output_onto(files[role], way, folder, "out.file")
    target = mine[role]
    before = target.read_bytes()
    code = main(command(sub, mine, output))
    err = capsys.readouterr().err
    assert code == 2, err
    assert "is the input" in err and "Traceback" not in err and err.count("\n") == 1, err
    assert target.read_bytes() == before


def test_each_subcommand_runs_when_its_output_is_elsewhere(files, tmp_path, capsys):
    for sub in ("reproduce", "export", "export --float32"):
        assert main(command(sub, files, tmp_path / "fine.out")) == 0, capsys.readouterr().err
        assert (tmp_path / "fine.out").stat().st_size > 0
        (tmp_path / "fine.out").unlink()


def test_the_cases_cover_every_subcommand_that_writes():
    writers = {"train", "reproduce", "export", "experiment"}
    assert {sub.split()[0] for sub in INPUTS} == writers
    for sub, roles in INPUTS.items():  # every input of every subcommand, at least by links
        for role in roles:
            assert {"a link to it", "a hard link"} <= {w for s, r, w in CASES
                                                       if (s, r) == (sub, role)}
