"""Shared test switches.

``require_ros()`` is how a test module (or test) declares that it needs ROS 2: rclpy, the message
packages the nodes use and the test harness's ``domain_coordinator``. What a missing one does
depends on ``TETHER_SIM_REQUIRE_ROS``:

* unset (or anything but ``1``): the module is skipped, so a core-only install
  (``requirements.txt`` without ``requirements-ros.txt``) still runs every physics test;
* ``1`` (``make test`` sets it, and so ``.ci/run``): the run fails, naming what is missing, so CI
  cannot turn green with the ROS tests skipped.

The same switch covers the optional extras the suite tests (``require_extra``: Dask's ``distributed``).

The ROS test modules import it as ``from conftest import require_ros`` (this directory is on
``sys.path``, as for ``ros_harness``) and call it before importing anything of ROS.
"""

from __future__ import annotations

import importlib
import os
from typing import NoReturn

import pytest

REQUIRE_ROS_ENV = "TETHER_SIM_REQUIRE_ROS"

ROS_MODULES: tuple[str, ...] = (
    "rclpy",
    "builtin_interfaces.msg",
    "std_msgs.msg",
    "geometry_msgs.msg",
    "nav_msgs.msg",
    "sensor_msgs.msg",
    "diagnostic_msgs.msg",
    "rosgraph_msgs.msg",
    "rcl_interfaces.msg",
    "std_srvs.srv",
    "domain_coordinator",
)
"""What the ROS tests need: rclpy, every message package of the nodes, the domain-id reservation."""


def ros_required() -> bool:
    """True when missing ROS must fail the run (``TETHER_SIM_REQUIRE_ROS=1``)."""
    return os.environ.get(REQUIRE_ROS_ENV, "") == "1"


def ros_missing(reason: str) -> NoReturn:
    """Skip the calling test module for ``reason``, or fail the run under ``TETHER_SIM_REQUIRE_ROS=1``."""
    if ros_required():
        pytest.fail(f"{reason}, and {REQUIRE_ROS_ENV}=1 requires the ROS tests to run "
                    "(install requirements-ros.txt, or unset it to skip them)", pytrace=False)
    pytest.skip(f"{reason} (ROS test skipped; {REQUIRE_ROS_ENV}=1 makes this an error)", allow_module_level=True)


def require_ros(*modules: str) -> None:
    """Import ``modules`` (default: :data:`ROS_MODULES`); if one is missing, :func:`ros_missing`."""
    for name in modules or ROS_MODULES:
        try:
            importlib.import_module(name)
            continue
        except ImportError as exc:
            reason = f"cannot import {name} ({exc})"
        ros_missing(reason)


def require_extra(name: str) -> object:
    """Import the optional extra ``name`` (e.g. ``distributed``, the Dask extra) for the calling test, or skip it;
    under ``TETHER_SIM_REQUIRE_ROS=1`` (``make test``, which installs every extra) a missing one fails instead."""
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        reason = f"cannot import {name} ({exc})"
    if ros_required():
        pytest.fail(f"{reason}, and {REQUIRE_ROS_ENV}=1 requires every optional extra's tests to run "
                    "(make test installs them)", pytrace=False)
    pytest.skip(f"{reason} (skipped; {REQUIRE_ROS_ENV}=1 makes this an error)")


def pytest_report_header(config: pytest.Config) -> str:
    mode = "required (missing ROS fails the run)" if ros_required() else "skipped where ROS is missing"
    return f"ROS tests: {mode} [{REQUIRE_ROS_ENV}={os.environ.get(REQUIRE_ROS_ENV, '')}]"
