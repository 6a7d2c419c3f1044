"""Any serial URDF arm, without viser: kinematics and IK, the closed loop of Fig. 2 (eq. 13,
18), where the arm can draw, joint trajectories and learned kinematics."""
