"""The parameter tree: loading, validation, overrides, documentation."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tether_sim.params import (
    ParameterError,
    check_value,
    check_values,
    load_params,
    parameter_spec,
    parameter_specs,
    parse_override,
    range_text,
    with_overrides,
)


def test_defaults_are_the_notes_tether() -> None:
    p = load_params()
    # Table 1 of the note
    assert p.tether.length == 980.0
    assert p.tether.diameter == 0.0158
    assert p.tether.mass_per_length == 0.300
    assert p.tether.elastic_modulus == 16.3e9
    assert p.tether.drag_tangential == 0.035
    assert p.tether.drag_normal == 1.17


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ({"tether.nodes": 2}, "tether.nodes = 2: expected an integer in [3, 100000]"),
        ({"tether.length": -5.0}, "tether.length = -5.0: expected a number in (0, 100000]"),
        ({"tether.elastic_modulus": 0.0}, "tether.elastic_modulus = 0.0: expected a number in (0, 1e+13]"),
        ({"sim.theta": 0.4}, "sim.theta = 0.4: expected a number in [0.5, 1]"),
        ({"sim.dt": "fast"}, "sim.dt = 'fast': expected a number"),
        ({"sim.dt": float("nan")}, "sim.dt = nan"),
        ({"tether.nodes": 10.5}, "tether.nodes = 10.5: expected an integer"),
        ({"tether.nodes": True}, "tether.nodes = True: expected an integer"),
        ({"atmosphere.model": "mars"}, "atmosphere.model = 'mars': expected one of 'isa', 'fixed'"),
        ({"tether.colour": 1}, "tether.colour: unknown parameter"),
        ({"drum.speed": 1}, "unknown parameter section 'drum'"),
    ],
)
def test_bad_values_name_the_key_and_the_range(override: dict, fragment: str) -> None:
    with pytest.raises(ParameterError) as info:
        load_params(overrides=override)
    assert fragment in str(info.value)


def test_unknown_key_in_a_file_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(
        textwrap.dedent(
            """
            /**:
              ros__parameters:
                tether:
                  lenght: 900.0
            """
        )
    )
    with pytest.raises(ParameterError, match=r"tether\.lenght: unknown parameter \(in .*bad.yaml\)"):
        load_params(path)


def test_partial_file_overlays_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "short.yaml"
    path.write_text("/**:\n  ros__parameters:\n    tether:\n      length: 500.0\n      elastic_modulus: 5e9\n")
    p = load_params(path)
    assert p.tether.length == 500.0
    assert p.tether.elastic_modulus == 5e9  # YAML 1.2 float, as ROS 2 reads it
    assert p.tether.diameter == load_params().tether.diameter


def test_not_a_parameter_file(tmp_path: Path) -> None:
    path = tmp_path / "plain.yaml"
    path.write_text("tether:\n  length: 1\n")
    with pytest.raises(ParameterError, match="no 'ros__parameters' entry"):
        load_params(path)
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        load_params(tmp_path / "missing.yaml")


def test_override_strings() -> None:
    assert parse_override("tether.elastic_modulus=5e9") == ("tether.elastic_modulus", 5e9)
    assert parse_override("atmosphere.model=fixed") == ("atmosphere.model", "fixed")
    with pytest.raises(ParameterError, match="expected key=value"):
        parse_override("tether.length")
    p = load_params(overrides=["tether.nodes=21"])
    assert p.tether.nodes == 21
    assert with_overrides(p, {"sim.dt": 0.01}).sim.dt == 0.01


def test_every_parameter_is_documented_in_docs_parameters() -> None:
    table = (Path(__file__).resolve().parent.parent / "docs" / "parameters.md").read_text()
    missing = [spec.name for spec in parameter_specs() if f"`{spec.name}`" not in table]
    assert not missing, f"parameters missing from docs/parameters.md: {missing}"
    for spec in parameter_specs():
        assert spec.unit and spec.doc, spec.name


def test_docs_parameter_table_is_current() -> None:
    """docs/parameters.md's table is exactly what `tether-sim params` prints for the shipped defaults."""
    from tether_sim.cli import parameter_table

    readme = (Path(__file__).resolve().parent.parent / "docs" / "parameters.md").read_text()
    start = readme.index("<!-- params-table:start -->\n") + len("<!-- params-table:start -->\n")
    end = readme.index("<!-- params-table:end -->")
    assert readme[start:end] == parameter_table(load_params()), "regenerate: tools/update_readme_params.py"


# ---------------------------------------------------------------------------------------------
# The one range check (check_value), used by the loader, the nodes and the wind models
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("a", 3, float, 0.0, 5.0), 3.0),
        (("a", np.float32(2.5), float, 0.0, 5.0), 2.5),
        (("n", 4.0, int, 3, 10), 4),
        (("n", np.int64(7), int, 3, 10), 7),
        (("flag", False, bool), False),
        (("model", "isa", str, None, None, False, False, ("isa", "fixed")), "isa"),
        (("topics", ("/a", "/b"), list), ["/a", "/b"]),
        (("topics", None, list), []),
    ],
)
def test_check_value_converts_to_the_kind(args: tuple, expected: object) -> None:
    value = check_value(*args)
    assert value == expected and type(value) is type(expected)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("a", 0.0, float, 0.0, 5.0, True), "a = 0.0: expected a number in (0, 5]"),
        (("a", 5.0, float, 0.0, 5.0, False, True), "a = 5.0: expected a number in [0, 5)"),
        (("a", float("inf"), float), "a = inf: expected a number in [-inf, inf]"),
        (("a", True, float, 0.0, 5.0), "a = True: expected a number in [0, 5]"),
        (("a", "3", float, 0.0, 5.0), "a = '3': expected a number in [0, 5]"),
        (("n", 2.5, int, 0, 5), "n = 2.5: expected an integer in [0, 5]"),
        (("flag", 1, bool), "flag = 1: expected true or false"),
        (("topics", "/a", list), "topics = '/a': expected a list of strings"),
        (("topics", ["/a", 1], list), "topics = ['/a', 1]: expected a list of strings"),
    ],
)
def test_check_value_refuses_with_one_line_naming_the_range(args: tuple, message: str) -> None:
    with pytest.raises(ParameterError) as caught:
        check_value(*args)
    assert str(caught.value) == message


def test_check_value_with_a_unit_and_another_error_type() -> None:
    with pytest.raises(ValueError, match=r"^x = 20000000\.0: expected a number in \[-1e\+07, 1e\+07\] m$") as caught:
        check_value("x", 2e7, float, -1e7, 1e7, unit="m", error=ValueError)
    assert not isinstance(caught.value, ParameterError)
    with pytest.raises(ValueError, match=r"^x = nan \(at index \(1, 0\)\): expected a number in \[0, 1\]$"):
        check_values("x", [[0.5], [float("nan")]], 0.0, 1.0)


def test_every_spec_checks_as_the_loader_does() -> None:
    """ParameterSpec.check is the loader's check: the same values refused with the same message."""
    base = load_params()
    for spec in parameter_specs():
        assert parameter_spec(spec.name) is not None and spec.allowed == range_text(
            spec.kind, spec.lo, spec.hi, spec.lo_open, spec.hi_open, spec.choices
        )
        if spec.kind is not float:
            continue
        for bad in (
            spec.lo if spec.lo_open else math.nextafter(spec.lo, -math.inf),
            spec.hi if spec.hi_open else math.nextafter(spec.hi, math.inf),
        ):
            with pytest.raises(ParameterError) as direct:
                spec.check(bad)
            with pytest.raises(ParameterError) as loaded:
                with_overrides(base, {spec.name: bad})
            assert str(direct.value) == str(loaded.value)
    with pytest.raises(KeyError, match=r"wind\.gale: not a parameter"):
        parameter_spec("wind.gale")
