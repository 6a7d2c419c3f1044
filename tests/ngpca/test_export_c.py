"""The C header of ``ngpca-studio export``: compiled with the system C compiler, run through
tests/c/harness.c and compared with the Python recall and reproduction."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.resources import sample_path
from ngpca.export_c import MAX_COMPONENTS, MAX_DIM, export_header, write_header
from ngpca.io import load_demo
from ngpca.sequence import (
    Reproducer,
    SequenceMetadata,
    SequenceModel,
    SequenceSettings,
    fit_sequence,
    rollout,
    start_at_ddr,
)
from tests.helpers.files import REPO
from tests.helpers.models import random_model

HARNESS = REPO / "tests" / "c" / "harness.c"
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]
N_STEPS = 1000
TOLERANCE = {False: 1e-9, True: 1e-4}  # metres per coordinate, double and --float32

CC = shutil.which("cc")


@pytest.fixture(autouse=True, scope="module")
def compilers():
    """The system C compiler and Debian's Cortex-M4 cross compiler, which
    ``scripts/test.sh`` installs."""
    missing = [tool for tool in ("cc", "arm-none-eabi-gcc") if shutil.which(tool) is None]
    if missing:
        pytest.fail(f"the C header tests need {' and '.join(missing)}: run "
                    f"`bash scripts/test.sh`, which installs them")


def compile_harness(header: str, folder: Path) -> Path:
    """Write ``header`` as folder/model.h and build the harness against it (-Werror)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "model.h").write_text(header)
    exe = folder / "harness"
    subprocess.run([CC, *CFLAGS, "-I", str(folder), "-o", str(exe), str(HARNESS)],
                   check=True, capture_output=True, text=True)
    return exe


def c_rollout(exe: Path, x0, n_steps: int, reverse: bool, offset=()
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (n + 1, 3), winners (n,) and step seconds (n,) of the C identity-plant
    rollout, moved by ``offset`` (P_d) if given."""
    args = [str(exe), "rollout", str(n_steps), str(int(reverse)),
            *(repr(float(v)) for v in [*x0, *offset])]
    rows = np.loadtxt(subprocess.run(args, check=True, capture_output=True,
                                     text=True).stdout.splitlines())
    return rows[:, :-2], rows[1:, -2].astype(int), rows[1:, -1]


MODELS = {  # the shipped samples with fit_sequence's defaults (window 4), and windows of 2
    "square": ("square", SequenceSettings()),
    "circle": ("circle", SequenceSettings()),
    "figure_eight": ("figure_eight", SequenceSettings()),
    "square_window2": ("square", SequenceSettings(window=2)),
    "figure_eight_paper": ("figure_eight", SequenceSettings.paper()),
}


@pytest.fixture(scope="module")
def trained():
    """name -> (model, demonstration) for every entry of MODELS."""
    out = {}
    for name, (sample, settings) in MODELS.items():
        _, X = load_demo(sample_path(sample))
        out[name] = (fit_sequence(X, settings), X)
    return out


@pytest.fixture(scope="module")
def harnesses(trained, tmp_path_factory):
    """(name, float32) -> the harness compiled against that model's header."""
    root = tmp_path_factory.mktemp("c")
    return {(name, f32): compile_harness(export_header(model, f32), root / f"{name}_{f32}")
            for name, (model, _) in trained.items() for f32 in (False, True)}


@pytest.mark.parametrize("float32", [False, True], ids=["double", "float32"])
@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
@pytest.mark.parametrize("name", list(MODELS))
def test_c_rollout_equals_python(trained, harnesses, name, reverse, float32):
    model, X = trained[name]
    for x0 in (X[0], start_at_ddr(X, 10.0, [1.0, 0.5, 0.3])):  # on the path and far from it
        positions, winners, seconds = c_rollout(harnesses[name, float32], x0, N_STEPS, reverse)
        expected = rollout(model, x0, N_STEPS, reverse=reverse)
        assert positions.shape == expected.positions.shape
        assert np.abs(positions - expected.positions).max() < TOLERANCE[float32]
        if not float32:
            np.testing.assert_array_equal(winners, expected.winners)
            # the motion in real time: each step as long as the Python reproduction's
            np.testing.assert_allclose(seconds, np.diff(expected.times), rtol=1e-12)


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_c_rollout_moved_by_an_offset_equals_python(trained, harnesses, reverse):
    model, X = trained["figure_eight"]
    offset = np.array([-0.07, 0.04, -0.02])  # P_d of eq. 13, negative parts included
    x0 = X[0] + offset
    positions, winners, seconds = c_rollout(harnesses["figure_eight", False], x0, N_STEPS,
                                            reverse, offset)
    expected = rollout(model, x0, N_STEPS, reverse=reverse, offset=offset)
    assert np.abs(positions - expected.positions).max() < TOLERANCE[False]
    np.testing.assert_array_equal(winners, expected.winners)
    np.testing.assert_allclose(seconds, np.diff(expected.times), rtol=1e-12)
    unmoved, _, _ = c_rollout(harnesses["figure_eight", False], X[0], N_STEPS, reverse)
    assert np.abs(positions - (unmoved + offset)).max() < 1e-9


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_a_model_without_paces_exports_one_duration_per_unit(trained, tmp_path, reverse):
    """A model saved before paces were kept: the header times a step by its winner alone,
    as the Python reproduction does; a paced model's header bounds the timed length."""
    model, X = trained["square"]
    assert "#define NGPCA_MIN_STEP" in export_header(model)
    old = model.with_metadata(step_paces=[], reverse_step_paces=[])
    header = export_header(old)
    assert "NGPCA_MIN_STEP" not in header and "ngpca__step_seconds[" in header
    exe = compile_harness(header, tmp_path)
    x0 = start_at_ddr(X, 10.0, [1.0, 0.5, 0.3])
    _, winners, seconds = c_rollout(exe, x0, 200, reverse)
    expected = rollout(old, x0, 200, reverse=reverse)
    np.testing.assert_array_equal(winners, expected.winners)
    np.testing.assert_allclose(seconds, np.diff(expected.times), rtol=1e-12)


def test_the_far_start_exercises_the_memory_test(trained):
    """From the far start the memory fails its test on some steps: always trusting the memory
    gives another motion (so the equivalence above covers the C memory test)."""
    model, X = trained["square"]
    x0 = start_at_ddr(X, 10.0, [1.0, 0.5, 0.3])
    gated, trusting = Reproducer(model, x0), Reproducer(model, x0, memory_threshold=np.inf)
    differ = False
    for _ in range(100):
        a, b = gated.predict()[0], trusting.predict()[0]
        gated.observe(a)
        trusting.observe(b)
        differ |= not np.allclose(a, b, rtol=0, atol=1e-6)
    assert differ


@pytest.mark.parametrize("name", list(MODELS))
def test_the_far_start_exercises_the_pull_to_the_support(trained, name):
    """The far start's first step is pulled in to the winner's support: the paper's
    unbounded completion goes elsewhere (so the equivalence above covers the C pull)."""
    model, X = trained[name]
    x0 = start_at_ddr(X, 10.0, [1.0, 0.5, 0.3])
    pulled = rollout(model, x0, 1).positions[1]
    paper = rollout(model, x0, 1, support=None).positions[1]
    assert np.linalg.norm(pulled - paper) > 0.1 * np.linalg.norm(paper - x0)


def c_complete(exe: Path, P: np.ndarray, known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ngpca_complete on every row of ``P`` with masks ``known`` (n, d)."""
    text = "\n".join(" ".join([*(repr(float(v)) for v in p), *(str(int(k)) for k in mask)])
                     for p, mask in zip(P, known, strict=True))
    rows = np.loadtxt(subprocess.run([str(exe), "complete"], input=text + "\n", check=True,
                                     capture_output=True, text=True).stdout.splitlines(), ndmin=2)
    return rows[:, :-1], rows[:, -1].astype(int)


def random_masks(rng, n: int, d: int) -> np.ndarray:
    """``n`` masks with at least one known and one unknown coordinate."""
    known = rng.random((n, d)) < 0.5
    known[:, 0], known[:, -1] = True, False
    return rng.permuted(known, axis=1)


def test_c_complete_equals_complete_masked_on_a_trained_model(trained, harnesses):
    model, X = trained["figure_eight"]
    rng = np.random.default_rng(0)
    d = model.estimator.n_features_in_
    P = np.hstack([X[i:i + 40] for i in range(4)]) + rng.normal(0, 0.005, (40, d))
    known = random_masks(rng, 40, d)
    z, winners = c_complete(harnesses["figure_eight", False], P, known)
    for p, mask, zi, wi in zip(P, known, z, winners, strict=True):
        expected, winner = model.estimator.complete_masked(p, known=mask)
        assert wi == winner
        np.testing.assert_allclose(zi, expected, rtol=0, atol=1e-12)


def test_c_complete_with_many_components(tmp_path):
    """q = 5: the LDL^T solve of a general q x q system (the trained models have q = 2)."""
    rng = np.random.default_rng(1)
    model = SequenceModel(random_model(7, 8, 5, rng), SequenceMetadata(window=2))
    exe = compile_harness(export_header(model), tmp_path)
    P = rng.normal(size=(30, 8))
    known = random_masks(rng, 30, 8)
    z, winners = c_complete(exe, P, known)
    for p, mask, zi, wi in zip(P, known, z, winners, strict=True):
        expected, winner = model.estimator.complete_masked(p, known=mask)
        assert wi == winner
        np.testing.assert_allclose(zi, expected, rtol=0, atol=1e-10)


def test_header_is_self_contained_and_compiles_unused(trained, tmp_path):
    """Only <string.h>; no allocation or I/O; a translation unit that includes the header and
    calls nothing compiles cleanly (no unused-function or unused-variable warnings)."""
    for float32 in (False, True):
        header = export_header(trained["square"][0], float32)
        assert re.findall(r"#include\s*<([^>]+)>", header) == ["string.h"]
        code = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
        assert not re.search(r"\b(malloc|calloc|realloc|free|printf|puts|fopen)\s*\(", code)
        assert not re.search(r"static\s+(ngpca_real|int|unsigned)", code)  # no mutable state
        (tmp_path / "model.h").write_text(header)
        unit = tmp_path / "unit.c"
        unit.write_text('#include "model.h"\nint main(void) { return NGPCA_DIM != 12; }\n')
        subprocess.run([CC, *CFLAGS, "-I", str(tmp_path), "-o", str(tmp_path / "unit"),
                        str(unit)], check=True, capture_output=True)
        assert subprocess.run([str(tmp_path / "unit")]).returncode == 0
        assert ("typedef float ngpca_real;" in header) is float32


def test_float32_header_compiles_for_a_cortex_m4_without_double_arithmetic(trained, tmp_path):
    """-Os for the Cortex-M4 (single-precision FPU) with -Werror -Wdouble-promotion: no
    warning, and no soft-float double routine (__aeabi_d*) is needed."""
    (tmp_path / "model.h").write_text(export_header(trained["figure_eight"][0], float32=True))
    unit = tmp_path / "unit.c"
    unit.write_text('#include "model.h"\n'
                    "int step(ngpca_reproducer *r, ngpca_real next[NGPCA_POINT])\n"
                    "{ const int w = ngpca_reproducer_predict(r, next);\n"
                    "  ngpca_reproducer_observe(r, next);\n"
                    "  return ngpca_step_seconds(r, w) > (ngpca_real)1 ? -w : w; }\n"
                    "int fill(const ngpca_real p[NGPCA_DIM], const unsigned char k[NGPCA_DIM],\n"
                    "         ngpca_real z[NGPCA_DIM]) { return ngpca_complete(p, k, z); }\n")
    obj = tmp_path / "unit.o"
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                    "-mfpu=fpv4-sp-d16", "-Os", "-std=c99", "-Wall", "-Wextra", "-pedantic",
                    "-Wdouble-promotion", "-Werror", "-c", "-I", str(tmp_path), "-o", str(obj),
                    str(unit)], check=True, capture_output=True)
    undefined = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], check=True,
                               capture_output=True, text=True).stdout
    assert "__aeabi_d" not in undefined


def test_contract_macros(trained):
    model, _ = trained["square"]
    header = export_header(model)
    for name, value in (("DIM", 12), ("POINT", 3), ("WINDOW", 4), ("UNITS", 30)):
        assert f"#define NGPCA_{name} {value}\n" in header


def test_unsupported_models_raise_and_write_nothing(tmp_path):
    rng = np.random.default_rng(2)
    target = tmp_path / "model.h"
    plain = random_model(3, 6, 2, rng)  # no window metadata: not a sequence model
    with pytest.raises(ValueError, match="not a sequence model"):
        write_header(plain, target)
    wide = SequenceModel(random_model(3, MAX_DIM + 2, 2, rng), SequenceMetadata(window=2))
    with pytest.raises(ValueError, match="MAX_DIM"):
        write_header(wide, target)
    deep = SequenceModel(random_model(3, 2 * (MAX_COMPONENTS + 1), MAX_COMPONENTS + 1, rng),
                         SequenceMetadata(window=2))
    with pytest.raises(ValueError, match="MAX_COMPONENTS"):
        write_header(deep, target)
    odd = SequenceModel(random_model(3, 7, 2, rng), SequenceMetadata(window=2))
    with pytest.raises(ValueError, match="not made of 2 points"):
        write_header(odd, target)
    assert list(tmp_path.iterdir()) == []


def test_cli_export_matches_cli_reproduce(trained, tmp_path, capsys):
    """`ngpca-studio export` then the harness gives `ngpca-studio reproduce`'s CSV."""
    model, X = trained["circle"]
    model.save(tmp_path / "circle.npz")
    start = ",".join(repr(float(v)) for v in X[0])
    assert main(["reproduce", str(tmp_path / "circle.npz"), "--steps", str(N_STEPS),
                 "--start", start, "--reverse", "-o", str(tmp_path / "out.csv")]) == 0
    assert main(["export", str(tmp_path / "circle.npz"), "-o", str(tmp_path / "c" / "model.h")
                 ]) == 0
    exe = compile_harness((tmp_path / "c" / "model.h").read_text(), tmp_path / "c")
    positions, _, _ = c_rollout(exe, X[0], N_STEPS, reverse=True)
    _, expected = load_demo(tmp_path / "out.csv")
    assert np.abs(positions - expected).max() < 1e-9  # the CSV keeps 9 significant digits

    plain = random_model(3, 6, 2, np.random.default_rng(3))
    plain.save(tmp_path / "plain.npz")
    capsys.readouterr()
    assert main(["export", str(tmp_path / "plain.npz"), "-o", str(tmp_path / "plain.h")]) == 2
    assert "not a sequence model" in capsys.readouterr().err
    assert not (tmp_path / "plain.h").exists()


@pytest.mark.parametrize("float32", [False, True], ids=["double", "float32"])
def test_the_header_s_square_root_is_correctly_rounded_nearly_everywhere(trained, tmp_path,
                                                                         float32):
    """The step's length needs a square root without <math.h>: Newton's iteration after an
    exact scaling by powers of 4, within an ulp of the correctly rounded root from the
    smallest to the largest numbers (and 0, inf, nan as themselves)."""
    (tmp_path / "model.h").write_text(export_header(trained["square"][0], float32))
    unit = tmp_path / "sqrt.c"
    unit.write_text('#include <stdio.h>\n#include <stdlib.h>\n#include "model.h"\n'
                    "int main(int argc, char **argv)\n{ int i;\n"
                    "  for (i = 1; i < argc; ++i)\n"
                    '    printf("%.17g\\n", (double)ngpca__sqrt((ngpca_real)strtod(argv[i], 0)));\n'
                    "  return 0; }\n")
    exe = tmp_path / "sqrt"
    subprocess.run([CC, *CFLAGS, "-I", str(tmp_path), "-o", str(exe), str(unit)], check=True,
                   capture_output=True)
    dtype = np.float32 if float32 else np.float64
    info = np.finfo(dtype)
    rng = np.random.default_rng(5)
    x = np.r_[info.tiny, info.max, info.smallest_subnormal, 1.0, 2.0, 4.0, 0.25, 1e-6, 9e-6,
              10.0 ** rng.uniform(np.log10(info.tiny), np.log10(float(info.max)), 200)
              ].astype(dtype)
    out = subprocess.run([str(exe), *(repr(float(v)) for v in x)], check=True,
                         capture_output=True, text=True).stdout.split()
    got = np.array(out, dtype=float).astype(dtype)
    expected = np.sqrt(x)
    assert (np.abs(got - expected) <= np.spacing(expected)).all()
    special = subprocess.run([str(exe), "0", "inf", "nan"], check=True, capture_output=True,
                             text=True).stdout.split()
    assert special[0] == "0" and special[1] == "inf" and special[2].endswith("nan")
