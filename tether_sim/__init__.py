"""tether_sim: a tethered-aerostat simulator (Bliek's extensible cable by the box method, a 3-DOF hull).

The modules of this package are the ROS-free core: none imports rclpy or a message package.
"""

__version__ = "0.1.0"
