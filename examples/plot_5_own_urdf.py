"""
A URDF of your own
==================

Any serial arm described by a URDF works. Here a three-joint arm is written out as text and
loaded with a home pose (its end effector is the tip of the longest actuated chain, on
through a fixed joint to its tool frame); the shipped circle is moved in front of it,
learned, and played back through the arm: the result is a joint trajectory, one column per
joint, ready for a robot driver (``ngpca-studio reproduce --through-arm`` writes the same
as CSV).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from app.arm.joint_trajectory import reproduce_through_arm
from app.arm.kinematics import Arm
from app.resources import load_sample
from ngpca.sequence import fit_sequence


def link(name, length):
    return (f'<link name="{name}"><visual><origin xyz="0 0 {length / 2}"/><geometry>'
            f'<cylinder radius="0.02" length="{length}"/></geometry></visual></link>')


def joint(name, parent, child, z, axis):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="0 0 {z}"/><axis xyz="{axis}"/>'
            f'<limit lower="-2.6" upper="2.6" effort="1" velocity="1"/></joint>')


URDF = "".join([
    '<robot name="three_joints">', link("base", 0.1), link("upper", 0.3), link("fore", 0.25),
    link("hand", 0.15), '<link name="tool"/>', joint("yaw", "base", "upper", 0.1, "0 0 1"),
    joint("shoulder", "upper", "fore", 0.3, "0 1 0"),
    joint("elbow", "fore", "hand", 0.25, "0 1 0"),
    '<joint name="tip" type="fixed"><parent link="hand"/><child link="tool"/>'
    '<origin xyz="0 0 0.15"/></joint>', "</robot>"])

with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "three_joints.urdf"
    path.write_text(URDF)
    arm = Arm.load(path, home=[0.0, 0.5, 1.2])  # elbow bent: the arm faces +x
print(f"{arm.n_joints} joints {arm.joint_names}, end effector {arm.ee_link!r}")

t, X = load_sample("circle")
X = (X - X.mean(axis=0)) * 0.8 + [0.3, 0.0, 0.35]  # in front of this arm, 8 cm across
print(f"reachable: {arm.reachable(X).mean():.0%} of the circle")
model = fit_sequence(X, t=t, seed=0)
times, positions, joints = reproduce_through_arm(model, arm, X[0], n_steps=150)

# %%
fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
ax.plot(X[:, 1], X[:, 2], color="0.75", lw=3, label="the circle, moved")
ax.plot(positions[:, 1], positions[:, 2], color="tab:orange", lw=1, label="through the arm")
ax.set(xlabel="y (m)", ylabel="z (m)", aspect="equal", title="end effector")
ax.legend(fontsize=8)
for column, name in zip(joints.T, arm.joint_names, strict=True):
    bx.plot(times, column, label=name)
bx.set(xlabel="t (s)", ylabel="joint value (rad)", title="the joint trajectory")
bx.legend(fontsize=8)
plt.show()
