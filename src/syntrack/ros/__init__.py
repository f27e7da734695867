"""syntrack on ROS 2 (the `ros` extra): the network sandbox every rclpy process runs in.

Only this package and syntrack.cli may import it; importing syntrack.ros.sandbox does not import
rclpy, so a process can check (and refuse) its sandbox before anything touches DDS.
"""
