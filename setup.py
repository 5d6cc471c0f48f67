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
    # The ROS-free core's needs; versions are pinned in requirements.txt. ROS 2 itself comes from
    # the distribution in a colcon workspace, or from requirements-ros.txt (PyPI wheels).
    install_requires=["numpy", "scipy", "pyyaml", "matplotlib"],
    zip_safe=True,
    entry_points={
        "console_scripts": [
            "tether-sim = tether_sim.cli:main",
        ],
    },
)
