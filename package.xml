<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tether_sim</name>
  <version>0.1.0</version>
  <description>Tethered-aerostat simulator: Bliek's nonlinear extensible tether solved by the box method, a 3-DOF longitudinal hull, one-cosine gusts and von Karman turbulence.</description>
  <maintainer email="tether-sim@example.com">tether_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The ROS-free core (tether_sim/). Every runtime dependency has a rosdep key (ros/rosdistro,
       rosdep/python.yaml). Versions tested: requirements.txt. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>       <!-- the compiled step; brings llvmlite -->
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>        <!-- progress bars of the long studies -->
  <!-- Pip-only (no system package; these rosdep keys install with pip): mcap-ros2-support, which
       brings mcap (the rosbag2-compatible MCAP files of tether_sim.bag), and rosbags (CDR of the
       offline bags; the tests' independent bag reader), with their own pip dependencies (zstandard,
       lz4, apsw, ruamel.yaml). Optional, no rosdep key: dask and distributed (the 'dask' extra of
       setup.py, requirements-dask.txt) for the studies on a Dask cluster. -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <!-- the nodes: gust_node, aerostat_node, recorder_node, replay_node, winch_controller -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>domain_coordinator</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
