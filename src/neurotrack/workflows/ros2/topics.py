"""The topics the two nodes share (remap them with ``--ros-args -r /neurotrack/odom:=/odom``)."""

from __future__ import annotations

ODOM = "/neurotrack/odom"                  # nav_msgs/Odometry: pose in odom, twist in base_link (wheeled robots)
JOINT_STATES = "/neurotrack/joint_states"  # sensor_msgs/JointState: wheel speeds, or the pendulum's joints
INPUT = "/neurotrack/input"                # std_msgs/Float64MultiArray: the plant input (wheel torques, voltages)
CLOCK = "/clock"                           # rosgraph_msgs/Clock: the simulated time (ros2-sim publishes it)

CONTROLLER_NODE = "neurotrack_controller"
SIM_NODE = "neurotrack_sim"
