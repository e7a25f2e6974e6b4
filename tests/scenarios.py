"""Small scenario files written by the tests (a short plan of the paper's planar chaser)."""

#: the planar 2-DoF chaser from a joint start to a joint goal, 40 vertices per tree; ROBOT is
#: replaced by the [robot] table's keys
PLANAR_JOINT_GOAL = """
name = "short"
[robot]
ROBOT
[start]
joints = [0.982, -2.608]
base_attitude = [0.0]
[goal]
joints = [0.9, -2.4]
base_attitude = [0.01]
[tolerance]
end_effector = 0.05
base_attitude = 5.0
[planner]
n_vertices = 40
batch_size = 8
exact_arrival = false
"""
