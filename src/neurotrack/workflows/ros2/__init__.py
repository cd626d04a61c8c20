"""ROS 2 nodes (the ``ros`` extra): the controller runtime (``controller_node``) and the simulated robot
(``sim_node``), sharing the topics of ``topics`` and the message layouts of ``message_layout``; see docs/ros2.md.

Importing this package needs no ROS; its node modules import rclpy and the message packages.
"""
