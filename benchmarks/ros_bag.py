"""Size and speed of a ROS 2 bag of a 1,000-step run through the arm (:mod:`app.arm.ros_bag`).

For the MiniARM and the Panda (``example-robot-data``, a test extra): the circle sample placed
for the arm, learned with the defaults, reproduced for 1,000 steps through the arm with
e = 0.05; then, best of three, the time to write the bag as MCAP and as sqlite3 (``.db3``),
its size, and the time to read every message back and deserialise it with ``rosbags``' reader
and with ``mcap`` + ``mcap-ros2-support``'s decoder. Run
``PYTHONPATH=. python benchmarks/ros_bag.py`` from the repository root.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from app.arm.joint_trajectory import reproduce_through_arm
from app.arm.kinematics import Arm
from app.arm.ros_bag import TYPESTORE, ArmRun, save_bag
from app.arm.workspace import placed_sample, sample_placement
from ngpca.sequence import carried_paths, fit_sequence
from tests.helpers import robots_dir

STEPS, REPEATS = 1000, 3


def best(function) -> float:
    """Best wall time of ``REPEATS`` calls, seconds."""
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def read_rosbags(path: Path) -> int:
    with Reader(path) as reader:
        return sum(1 for c, _, raw in reader.messages()
                   if TYPESTORE.deserialize_cdr(raw, c.msgtype) is not None)


def read_mcap(path: Path) -> int:
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return sum(1 for *_, decoded in reader.iter_decoded_messages() if decoded is not None)


def main() -> None:
    print(f"load: {os.getloadavg()[0]:.2f} (1 min)")
    for name, urdf in (("MiniARM", None), ("Panda", robots_dir()
                                             / "panda_description/urdf/panda.urdf")):
        arm = Arm.load(urdf)
        _, X = placed_sample("circle", sample_placement(arm))
        model = fit_sequence(X)
        start = carried_paths(model)[0][0]
        t, _, Q = reproduce_through_arm(model, arm, start, STEPS, noise=0.05, rng=0)
        run = ArmRun(t, Q, arm, model, carried_paths(model), 0.05, start, seed=0)
        with tempfile.TemporaryDirectory() as folder:
            for suffix in (".mcap", ".db3"):
                path = Path(folder) / f"run{suffix}"
                write = best(lambda path=path, run=run: save_bag(path, run))
                counts = {"rosbags": read_rosbags(path)}
                line = (f"{name} {suffix}: {len(t)} points, {t[-1]:.1f} s of motion; write "
                        f"{write * 1000:.0f} ms, {path.stat().st_size / 1e6:.2f} MB; read "
                        f"rosbags {best(lambda path=path: read_rosbags(path)) * 1000:.0f} ms")
                if suffix == ".mcap":
                    counts["mcap"] = read_mcap(path)
                    line += f", mcap {best(lambda path=path: read_mcap(path)) * 1000:.0f} ms"
                print(line + f"; messages {counts}")
    print(f"load: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
