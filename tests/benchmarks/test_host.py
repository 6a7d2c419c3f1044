"""The host a benchmark names beside its figures, read from ``/proc/cpuinfo``: its model,
its widest vector instructions and one core's float64 peak (clock x lanes x 2 x FMA units),
on planted cpuinfo texts of the two kinds of machine these benchmarks run on."""

import subprocess
from pathlib import Path

import pytest

from benchmarks.markdown import commit, cpu_info, machine, peak_gflops, vector_isa

XEON = """processor\t: 0
model name\t: Intel Xeon Processor (Cascadelake)
cpu MHz\t\t: 2600.000
flags\t\t: fpu sse sse2 avx fma avx2 avx512f avx512dq

processor\t: 1
model name\t: Intel Xeon Processor (Cascadelake)
cpu MHz\t\t: 1200.000
flags\t\t: fpu sse sse2
"""
EPYC = """processor\t: 0
model name\t: AMD EPYC
cpu MHz\t\t: 2445.414
flags\t\t: fpu sse sse2 avx fma avx2
"""


def test_the_first_processors_fields_are_read():
    info = cpu_info(XEON)
    assert info["model name"] == "Intel Xeon Processor (Cascadelake)"
    assert info["cpu MHz"] == "2600.000"


@pytest.mark.parametrize("text, isa, peak", [
    (XEON, "avx512f", 2.6 * 8 * 2 * 2),
    (EPYC, "avx2", 2.445414 * 4 * 2 * 2),
    ("cpu MHz : 3000\nflags : sse sse2\n", "sse2", 3.0 * 2 * 2 * 1),
])
def test_the_peak_is_the_hosts_clock_times_its_widest_lanes_and_fma_units(text, isa, peak):
    info = cpu_info(text)
    assert vector_isa(info)[0] == isa
    assert peak_gflops(info) == pytest.approx(peak)


def test_a_host_that_says_nothing_has_no_peak_and_still_a_name():
    assert peak_gflops({}) is None
    assert vector_isa({}) == ("none", 1)
    assert "cores" in machine({})


def test_the_machine_names_the_model_and_its_vector_instructions():
    assert machine(cpu_info(EPYC)).startswith("AMD EPYC, ")
    assert "AVX2" in machine(cpu_info(EPYC))


def test_a_page_names_the_checkouts_commit():
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True, check=True, cwd=Path(__file__).parent).stdout.strip()
    assert commit().split()[0] == head
