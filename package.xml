<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tether_sim</name>
  <version>0.1.0</version>
  <description>Tethered-aerostat simulator: Bliek's nonlinear extensible tether solved by the box method, a 3-DOF longitudinal hull, one-cosine gusts and von Karman turbulence.</description>
  <maintainer email="tether-sim@example.com">tether_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
