"""tether_sim: ament_python package (pip-installable and colcon-buildable)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "tether_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Tethered-aerostat simulator: Bliek's extensible tether by the box method, 3-DOF hull, gusts",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
    ],
    package_data={PACKAGE: ["data/*.json"]},  # ROS message definitions for offline bags; the note's data (note.py)
    # The ROS-free core's needs (mcap writes the bags, rosbags serializes their messages); pinned in
    # requirements.txt. ROS 2 itself (rclpy, the message packages) comes from the distribution in a
    # colcon workspace, or from requirements-ros.txt (PyPI wheels); it is never installed from here.
    install_requires=["numpy", "scipy", "numba", "pyyaml", "matplotlib", "mcap", "mcap-ros2-support", "rosbags",
                      "tqdm"],
    # optional: the multi-run studies on a Dask distributed cluster (--scheduler); pinned in requirements-dask.txt
    extras_require={"dask": ["dask==2026.8.0", "distributed==2026.8.0"]},
    zip_safe=True,
    entry_points={
        "console_scripts": [
            "tether-sim = tether_sim.cli:main",
            # the ROS 2 nodes (need rclpy and the message packages: requirements-ros.txt or a ROS install)
            "gust_node = gust_node.node:main",
            "aerostat_node = aerostat_node.node:main",
            "recorder_node = recorder_node.node:main",
            "replay_node = replay_node.node:main",
            "winch_controller = winch_controller.node:main",
            # ros2 param / service call / topic in their simplest forms (the ros2 CLI is not on PyPI)
            "tether-sim-ros = tether_sim_ros.cli:main",
        ],
    },
)
