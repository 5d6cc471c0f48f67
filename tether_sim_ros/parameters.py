"""Node parameters: the physics keys of the shared YAML, plus each node's own, declared and checked.

Physics parameters (``tether.length``, ``gust.speed``, ...) are declared from
:func:`tether_sim.params.parameter_specs` (description with unit, allowed values, ranges), with the
defaults of ``config/kari_32m.yaml`` (the file the command line reads); ``--ros-args -p key:=value``
and ``--ros-args --params-file FILE`` override them as usual (the shipped file's ``/**:`` matches
every node). Values are validated by the core (:func:`tether_sim.params.with_overrides`), so the
nodes accept exactly what the command line accepts; a node's own parameters go through the same
check (:func:`tether_sim.params.check_value`), and every descriptor's range and constraint text are
the table's (``floating_point_range``/``integer_range`` = ``[lo, hi]``, ``additional_constraints`` =
the allowed text; ROS ranges are closed, so an open end is enforced by the check only).

* At start, an invalid value raises :class:`StartupParameterError` (the runner prints it and exits
  with status 2).
* At run time, a change that fails validation is refused with the reason (``ros2 param set`` shows
  it); an accepted change is handed to the node's ``on_change`` callback.
* Types are fixed at declaration (a float stays a float): an integer given for a float key
  (``-p tether.length:=900`` at start, ``1`` at run time) is taken as that float, an integral float
  for an integer key as that integer; any other type is refused with the reason.
* In a node that rebuilds at its ``~/reset`` (``reset=True``: aerostat_node), when a change applies
  (:meth:`ParameterSet.applies`, stated in each descriptor) comes from the table: a physics key's
  :attr:`tether_sim.params.ParameterSpec.applies`, a node parameter's ``at_once``; the changes that
  apply at the reset wait in :attr:`ParameterSet.pending` until the node takes them
  (:meth:`ParameterSet.take_pending`). ``read-only`` keys are refused at run time in every node.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from tether_sim.params import (
    ParameterError,
    Params,
    check_value,
    flatten,
    load_params,
    parameter_spec,
    parameter_specs,
    range_text,
    with_overrides,
)

__all__ = ["NodeParameter", "ParameterSet", "StartupParameterError", "applies_table"]


class StartupParameterError(Exception):
    """A parameter given at start is invalid (exit status 2); the message names it and the range."""


@dataclass(frozen=True)
class NodeParameter:
    """A node's own parameter: name, default, unit, meaning and allowed values.

    ``kind`` is float, int, bool, str or list (a list of strings); the range ``[lo, hi]`` (open ends
    with ``lo_open``/``hi_open``) applies to numbers, ``choices`` to strings. ``at_once``: a change at
    run time takes effect at once (True) or at the node's next ``~/reset`` (False); ``read_only``
    keys are set at start only.
    """

    name: str
    default: Any
    description: str
    unit: str = "-"
    kind: type = float
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    at_once: bool = True

    @property
    def applies(self) -> str:
        """When a change at run time takes effect: ``'at once'``, ``'at ~/reset'`` or ``'read-only'``."""
        return "read-only" if self.read_only else "at once" if self.at_once else "at ~/reset"

    def allowed(self) -> str:
        """The allowed values as text, as the parameter table writes them (:func:`tether_sim.params.range_text`)."""
        return range_text(self.kind, self.lo, self.hi, self.lo_open, self.hi_open, self.choices)

    def check(self, value: Any) -> Any:
        """The value converted to ``kind``, or ParameterError naming the parameter and the allowed values.

        The table's check (:func:`tether_sim.params.check_value`), so a node's own parameter is
        refused with the same one-line message as a physics parameter.
        """
        return check_value(self.name, value, self.kind, self.lo, self.hi, self.lo_open, self.hi_open, self.choices)


def _descriptor(description: str, unit: str, allowed: str, kind: type, lo: Any, hi: Any, read_only: bool,
                applies: str | None) -> Any:
    text = f"{description} [{unit}]" if unit not in ("", "-") else description
    if applies is not None:
        text += f"; a change applies {applies}" if applies.startswith("at ") else f"; {applies}"
    descriptor = ParameterDescriptor(
        description=text,
        additional_constraints=allowed,
        read_only=read_only,
    )
    if kind is float and lo is not None and hi is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    elif kind is int and lo is not None and hi is not None:
        descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return descriptor


class ParameterSet:
    """Declares and validates a node's parameters (see the module docstring).

    ``physics``: dotted keys or whole sections of the parameter tree the node uses (e.g.
    ``["wind", "gust", "turbulence", "sim.dt"]``; None: all). ``own``: the node's own parameters.
    ``on_change(changes)`` receives ``{name: value}`` after a run-time change was accepted;
    :attr:`params` and :attr:`values` are already updated then. ``elsewhere``: sections of the table
    that another node uses (section: that node's name), declared so that the shared parameter file
    applies, and refused at run time with the reason. ``reset``: the node rebuilds from the parameters at
    its ``~/reset`` (aerostat_node), so a key applies when the table says (:meth:`applies`, :attr:`pending`,
    and the descriptors say it); otherwise the node applies every accepted change in ``on_change``.
    """

    def __init__(
        self,
        node: Node,
        own: Sequence[NodeParameter],
        physics: Iterable[str] | None = None,
        on_change: Callable[[dict[str, Any]], None] | None = None,
        elsewhere: Mapping[str, str] | None = None,
        reset: bool = False,
    ) -> None:
        self._node = node
        self._own = {p.name: p for p in own}
        self._on_change = on_change
        specs = parameter_specs()
        selection = None if physics is None else list(physics)
        self._physics = {
            s.name: s
            for s in specs
            if selection is None or s.name in selection or s.name.split(".")[0] in selection
        }
        # sections another node uses: declared (the shared parameter file gives every key to every node), never
        # used here, and refused at run time with the name of the node to set them on
        self._elsewhere = {s.name: owner for s in specs if s.name not in self._physics
                           for owner in [(elsewhere or {}).get(s.name.split(".")[0])] if owner}
        try:
            base = load_params()
        except ParameterError as exc:
            raise StartupParameterError(str(exc)) from None
        defaults = _flat(base)
        values: dict[str, Any] = {}
        self._kinds: dict[str, type] = {}
        self._applies: dict[str, str] = {}
        for name, spec in self._physics.items():
            self._kinds[name], self._applies[name] = spec.kind, spec.applies if reset else "at once"
            descriptor = _descriptor(spec.doc, spec.unit, spec.allowed, spec.kind, spec.lo, spec.hi, False,
                                     spec.applies if reset else None)
            values[name] = self._declare(name, defaults[name], descriptor, spec.allowed, spec.check)
        for name, owner in self._elsewhere.items():
            spec = parameter_spec(name)
            self._kinds[name], self._applies[name] = spec.kind, f"refused ({owner}'s)"
            descriptor = _descriptor(f"{owner}'s parameter, not used by this node: {spec.doc}", spec.unit, spec.allowed,
                                     spec.kind, spec.lo, spec.hi, False, self._applies[name])
            self._declare(name, defaults[name], descriptor, spec.allowed, spec.check)
        own_values: dict[str, Any] = {}
        for name, p in self._own.items():
            self._kinds[name], self._applies[name] = p.kind, p.applies if reset or p.read_only else "at once"
            descriptor = _descriptor(p.description, p.unit, p.allowed(), p.kind, p.lo, p.hi, p.read_only,
                                     p.applies if reset else None)
            default = Parameter.Type.STRING_ARRAY if p.kind is list and not p.default else p.default
            raw = self._declare(name, default, descriptor, p.allowed(), p.check)
            try:
                own_values[name] = p.check(raw)
            except ParameterError as exc:
                raise StartupParameterError(str(exc)) from None
        try:
            self.params: Params = with_overrides(base, values)
        except ParameterError as exc:
            raise StartupParameterError(str(exc)) from None
        self.values: dict[str, Any] = own_values
        self.pending: dict[str, Any] = {}
        """Accepted changes that apply at the next ``~/reset`` (name: value), until :meth:`take_pending`."""
        node.add_pre_set_parameters_callback(self._convert)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    def _declare(self, name: str, default: Any, descriptor: Any, allowed: str, check: Callable[[Any], Any]) -> Any:
        """Declare ``name`` with its type fixed by ``default``; an integer override of a float key is taken as that
        float (and an integral float for an integer key as that integer), any other type is refused (``check``:
        the key's check, which converts and names the allowed values)."""
        node = self._node
        try:
            return node.declare_parameter(name, default, descriptor).value
        except InvalidParameterTypeException:
            pass
        except InvalidParameterValueException as exc:
            raise StartupParameterError(f"{name}: {exc}; expected {allowed}") from None
        # the override has another type: declare it as given, check (and convert) it, then fix the type
        loose = ParameterDescriptor()
        loose.dynamic_typing = True
        given = node.declare_parameter(name, default, loose).value
        try:
            value = check(given)
        except ParameterError as exc:
            raise StartupParameterError(str(exc)) from None
        kind = Parameter.Type.from_parameter_value(value)  # the declared type, which the check converts to
        if kind.value != descriptor.type:
            raise StartupParameterError(f"{name} = {given!r}: expected {allowed}")
        node.set_descriptor(name, descriptor, Parameter(name, kind, value).get_parameter_value())
        return value

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def applies(self, name: str) -> str:
        """When a change of ``name`` takes effect: ``'at once'``, ``'at ~/reset'``, ``'read-only'`` or
        ``"refused (<node>'s)"`` (a key of ``elsewhere``)."""
        return self._applies[name]

    def take_pending(self) -> dict[str, Any]:
        """The changes waiting for the reset (:attr:`pending`), forgotten here: the caller applies them now."""
        pending, self.pending = self.pending, {}
        return pending

    def _convert(self, parameters: list[Parameter]) -> list[Parameter]:
        """rclpy's pre-set hook: an integer for a float key becomes that float, an integral float for an integer
        key that integer, so a value keeps its declared type (anything else reaches rclpy's type check)."""
        converted = []
        for parameter in parameters:
            kind = self._kinds.get(parameter.name)
            value = parameter.value
            if kind is float and parameter.type_ is Parameter.Type.INTEGER:
                parameter = Parameter(parameter.name, Parameter.Type.DOUBLE, float(value))
            elif (kind is int and parameter.type_ is Parameter.Type.DOUBLE and math.isfinite(value)
                  and float(value).is_integer()):
                parameter = Parameter(parameter.name, Parameter.Type.INTEGER, int(value))
            converted.append(parameter)
        return converted

    def _check(self, parameters: Sequence[Parameter]) -> tuple[Params, dict[str, Any]]:
        physics: dict[str, Any] = {}
        own: dict[str, Any] = {}
        for parameter in parameters:
            owner = self._elsewhere.get(parameter.name)
            if owner is not None:
                raise ParameterError(f"{parameter.name}: not used by {self._node.get_name()}; set it on {owner}")
            if parameter.name in self._physics:
                physics[parameter.name] = parameter.value
            elif parameter.name in self._own:
                own[parameter.name] = self._own[parameter.name].check(parameter.value)
        params = with_overrides(self.params, physics) if physics else self.params
        return params, own

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            self._check(parameters)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, parameters: list[Parameter]) -> None:
        params, own = self._check(parameters)
        self.params = params
        self.values.update(own)
        changes = {p.name: p.value for p in parameters if p.name in self._physics or p.name in self._own}
        self.pending.update({name: value for name, value in changes.items() if self._applies[name] == "at ~/reset"})
        if changes and self._on_change is not None:
            self._on_change(changes)


def _flat(params: Params) -> dict[str, Any]:
    return flatten({name: getattr(params, name) for name in params.__dataclass_fields__})


def applies_table(own: Sequence[NodeParameter], physics: Iterable[str] | None = None,
                  elsewhere: Mapping[str, str] | None = None) -> str:
    """The Markdown table of a node's parameters and when a change at run time takes effect, for a node that
    rebuilds at its reset (the rule :class:`ParameterSet` applies with ``reset=True`` and the same ``own``,
    ``physics`` and ``elsewhere``)."""
    selection = None if physics is None else list(physics)
    rows = [(p.name, p.applies, p.unit, p.allowed()) for p in own]
    for spec in parameter_specs():
        section = spec.name.split(".")[0]
        if selection is None or spec.name in selection or section in selection:
            rows.append((spec.name, spec.applies, spec.unit, spec.allowed))
        elif elsewhere and section in elsewhere:
            rows.append((spec.name, f"refused ({elsewhere[section]}'s)", spec.unit, spec.allowed))
    lines = ["| parameter | a change at run time applies | unit | allowed |", "|---|---|---|---|"]
    lines += [f"| `{name}` | {applies} | {unit} | {allowed} |" for name, applies, unit, allowed in rows]
    return "\n".join(lines) + "\n"
