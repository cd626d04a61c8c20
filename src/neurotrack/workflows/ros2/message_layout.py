"""Which ROS 2 message carries which piece of a plant's measurement (pure data: no ROS import).

A plant measures itself as a dict of arrays (``plant.measure``: ``{"q": (x, y, θ), "nu": (v, ω)}``). On the
wire a wheeled robot's pose and velocities travel as ``nav_msgs/Odometry`` and its wheel speeds, or a
manipulator's joints, as ``sensor_msgs/JointState`` (joints looked up by name, so a robot's message may
hold other joints in any order):

=================  ==========================================  ==========================================
plant kind         nav_msgs/Odometry                           sensor_msgs/JointState
=================  ==========================================  ==========================================
diffdrive          pose ``q``; twist ``nu`` = (v, ω)            —
diffdrive-wheels   pose ``q``; twist (v, ω) of the wheels (*)   ``w``: wheel_right, wheel_left (velocity)
mecanum            pose ``xi``; twist ``xi_dot`` in the body    ``wheel_rates``: wheel1..wheel4 (velocity)
double-pendulum    —                                           ``x``: joint1, joint2 (position, velocity)
any other plant    —                                           every measured component as a position,
                                                               named by the runtime's measurement names
=================  ==========================================  ==========================================

(*) published for viewers; the controller reads the wheel speeds. Odometry follows REP 103/105: the pose
in the ``odom`` frame (yaw as a quaternion), the twist in the robot's ``base_link`` frame, so a Mecanum
robot's world-frame ξ̇ is rotated by its heading on the way out and back on the way in.
"""

from __future__ import annotations

from dataclasses import dataclass

from neurotrack.errors import ConfigError

POSITION, VELOCITY, BOTH = "position", "velocity", "position+velocity"
UNICYCLE, WORLD = "unicycle", "world"  # twist conventions: (v, ω) in the body frame, or (ẋ, ẏ, θ̇) in the world


@dataclass(frozen=True)
class MessageLayout:
    """How one plant's measurement dict maps onto Odometry and JointState fields."""

    kind: str
    pose_key: str | None = None      # measurement piece (x, y, θ) -> Odometry pose
    twist_key: str | None = None     # measurement piece of velocities -> Odometry twist (read back by the controller)
    twist_frame: str = UNICYCLE
    wheel_twist: bool = False        # Odometry twist computed from the wheel speeds (display only)
    joint_key: str | None = None     # measurement piece -> JointState
    joint_names: tuple[str, ...] = ()
    joint_fields: str = VELOCITY

    @property
    def odometry(self) -> bool:
        return self.pose_key is not None

    @property
    def joints(self) -> bool:
        return self.joint_key is not None or self.kind == GENERIC


GENERIC = "*"
LAYOUTS = {
    "diffdrive": MessageLayout("diffdrive", pose_key="q", twist_key="nu"),
    "diffdrive-wheels": MessageLayout("diffdrive-wheels", pose_key="q", wheel_twist=True, joint_key="w",
                                      joint_names=("wheel_right", "wheel_left")),
    "mecanum": MessageLayout("mecanum", pose_key="xi", twist_key="xi_dot", twist_frame=WORLD,
                             joint_key="wheel_rates", joint_names=("wheel1", "wheel2", "wheel3", "wheel4")),
    "double-pendulum": MessageLayout("double-pendulum", joint_key="x", joint_names=("joint1", "joint2"),
                                     joint_fields=BOTH),
}


def message_layout(kind: str, measure_keys: tuple[str, ...]) -> MessageLayout:
    """The layout of plant ``kind``, checked against the keys its ``measure`` returns; a plant without a
    robot layout sends its whole flat measurement as JointState positions (``GENERIC``)."""
    layout = LAYOUTS.get(kind, MessageLayout(GENERIC, joint_fields=POSITION))
    if layout.kind == GENERIC:
        return layout
    wanted = {k for k in (layout.pose_key, layout.twist_key, layout.joint_key) if k is not None}
    if wanted != set(measure_keys):
        raise ConfigError(f"plant.kind: '{kind}' measures {', '.join(measure_keys)}, but its ROS 2 message layout "
                          f"carries {', '.join(sorted(wanted))}")
    return layout
