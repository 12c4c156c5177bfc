# robot_bridge
