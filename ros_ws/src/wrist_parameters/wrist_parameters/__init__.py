"""Node parameters as data (specs.py, ROS-free) and their declaration on an rclpy node (ros.py)."""
