"""Node parameters declared from a table: descriptors, typed getters, a clean exit on a bad value.

Each node lists its parameters as :class:`ParameterSpec` rows (name, default or type, description
with units, range) and declares them all with :class:`NodeParameters`. Every parameter gets a
:class:`rcl_interfaces.msg.ParameterDescriptor` (what ``ros2 param describe`` shows): its description,
its type, its range as a ``FloatingPointRange`` / ``IntegerRange`` (both ends included) where it has
one, further constraints in words, and ``read_only`` (the nodes read every parameter once, at start-up).

A parameter with a default always has a value. An *optional* parameter is declared with its type only
(``ParameterSpec("camera_fovy", Parameter.Type.DOUBLE, ...)``): it stays unset
(``Parameter.Type.NOT_SET``) unless given, and its getter returns None then, so that "not given"
differs from every value. An empty list given on the command line (``-p name:=[]``) has no type
either, and also counts as not given.

A value that is the wrong type, out of range, non-finite, of the wrong length or not one of the
choices raises :class:`ParameterError` (naming the parameter) while the node is constructed;
:func:`construct_node_or_exit` turns that into a FATAL log line on stderr and exit status
:data:`EXIT_BAD_PARAMETER`. Doubles must be written as doubles (``1000.0``, not ``1000``), as rclpy
types a parameter by its default.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import rclpy
import rclpy.logging
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from dlgp_interfaces.problem import Problem, resolve_problem

#: Exit status of a node that did not start because of a bad parameter (as for bad arguments).
EXIT_BAD_PARAMETER = 2
#: ``IntegerRange.to_value`` of an integer parameter without an upper bound (ROS integers are int64).
INT64_MAX = 2**63 - 1

#: What a :class:`ParameterSpec` row gives as its second entry: a default value, or only a type.
Default = bool | int | float | str | Parameter.Type

_TYPE_WORDS = {
    Parameter.Type.BOOL: "true or false",
    Parameter.Type.INTEGER: "an integer",
    Parameter.Type.DOUBLE: "a floating-point number (write 1.0, not 1)",
    Parameter.Type.STRING: "a string",
    Parameter.Type.DOUBLE_ARRAY: "a list of floating-point numbers (write [1.0, 0.0], not [1, 0])",
}

N = TypeVar("N", bound=Node)


class ParameterError(ValueError):
    """A parameter's value is unusable; ``name`` is the parameter (or several, comma-separated)."""

    def __init__(self, name: str, reason: str) -> None:
        super().__init__(f"parameter {name}: {reason}")
        self.name = name
        self.reason = reason


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of a node.

    ``default``: the value when not given (its type is the parameter's), or a ``Parameter.Type`` for an
    optional parameter without a default. ``description``: what it is, with its units. ``bounds``:
    ``(low, high)``, both included, for a double or an integer (``math.inf`` for no upper bound).
    ``length``: exact number of elements of a double array. ``choices``: the allowed strings.
    Every double (and element of a double array) must be finite.
    """

    name: str
    default: Default
    description: str
    bounds: tuple[float, float] | None = None
    length: int | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = True

    def __post_init__(self) -> None:
        kind = self.type
        if kind not in _TYPE_WORDS:
            raise TypeError(f"parameter {self.name}: type {kind.name} is not supported")
        if self.bounds is not None:
            if kind not in (Parameter.Type.DOUBLE, Parameter.Type.INTEGER):
                raise TypeError(f"parameter {self.name}: bounds need a double or an integer")
            low, high = self.bounds
            if not (math.isfinite(low) and low <= high):
                raise ValueError(f"parameter {self.name}: bad bounds {self.bounds}")
        if self.length is not None and kind != Parameter.Type.DOUBLE_ARRAY:
            raise TypeError(f"parameter {self.name}: a length needs a double array")
        if self.choices and kind != Parameter.Type.STRING:
            raise TypeError(f"parameter {self.name}: choices need a string")
        if not self.optional:
            self.check(self.default)  # the table's own default must pass its checks

    @property
    def optional(self) -> bool:
        """Declared with a type only: unset unless given."""
        return isinstance(self.default, Parameter.Type)

    @property
    def type(self) -> Parameter.Type:
        """The parameter's ROS type."""
        if isinstance(self.default, Parameter.Type):
            return self.default
        return Parameter.Type.from_parameter_value(self.default)

    def constraints(self) -> str:
        """The checks of :meth:`check` in words (the descriptor's ``additional_constraints``)."""
        words = []
        if self.bounds is not None:
            words.append(_bounds_words(self.bounds))
        if self.type == Parameter.Type.DOUBLE:
            words.append("finite")
        if self.type == Parameter.Type.DOUBLE_ARRAY:
            count = "" if self.length is None else f"{self.length} "
            words.append(f"{count}finite numbers")
        if self.choices:
            words.append("one of " + ", ".join(self.choices))
        if self.optional:
            words.append(
                "optional: unset unless given" + (", not empty" if self.type == Parameter.Type.STRING else "")
            )
        return "; ".join(words)

    def descriptor(self) -> ParameterDescriptor:
        """The ``ParameterDescriptor`` this parameter is declared with."""
        descriptor = ParameterDescriptor(
            name=self.name,
            type=self.type.value,
            description=self.description,
            additional_constraints=self.constraints(),
            read_only=self.read_only,
        )
        if self.bounds is not None:
            low, high = self.bounds
            if self.type == Parameter.Type.DOUBLE:
                descriptor.floating_point_range = [
                    FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
                ]
            else:
                top = INT64_MAX if math.isinf(high) else int(high)
                descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=top, step=1)]
        return descriptor

    def check(self, value: Any) -> None:
        """Raise :class:`ParameterError` unless ``value`` (given or default) passes every check."""
        if self.type == Parameter.Type.DOUBLE and not math.isfinite(value):
            raise self.error(f"{value!r} is not finite")
        if self.bounds is not None and not self.bounds[0] <= value <= self.bounds[1]:
            raise self.error(f"{value!r} is out of range, must be {_bounds_words(self.bounds)}")
        if self.type == Parameter.Type.DOUBLE_ARRAY:
            values = list(value)
            if self.length is not None and len(values) != self.length:
                raise self.error(f"{values} has {len(values)} numbers, needs {self.length}")
            if not all(math.isfinite(v) for v in values):
                raise self.error(f"{values} is not finite")
        if self.choices and value not in self.choices:
            raise self.error(f"{value!r} is not one of {', '.join(self.choices)}")
        if self.optional and self.type == Parameter.Type.STRING and value == "":
            raise self.error("empty: leave it unset instead")

    def error(self, what: str) -> ParameterError:
        """``parameter NAME: WHAT -- DESCRIPTION``."""
        return ParameterError(self.name, f"{what} -- {self.description}")


class NodeParameters:
    """The parameters of ``node``, declared from ``specs`` (see the module docstring), read by type.

    Every value is checked once, here; the getters return it as declared (read-only: it never changes).
    """

    def __init__(self, node: Node, specs: Sequence[ParameterSpec]) -> None:
        self._specs: dict[str, ParameterSpec] = {}
        self._values: dict[str, Any] = {}
        for spec in specs:
            if spec.name in self._specs:
                raise ValueError(f"parameter {spec.name} listed twice")
            self._specs[spec.name] = spec
            self._values[spec.name] = _declare(node, spec)

    @property
    def specs(self) -> tuple[ParameterSpec, ...]:
        """The table the parameters were declared from."""
        return tuple(self._specs.values())

    def is_given(self, name: str) -> bool:
        """Whether an optional parameter was given (a parameter with a default always has a value)."""
        self._spec(name)
        return self._values[name] is not None

    # get_*: a parameter with a default; optional_*: one declared by type only (None: not given).
    def get_bool(self, name: str) -> bool:
        return bool(self._required(name, Parameter.Type.BOOL))

    def get_int(self, name: str) -> int:
        return int(self._required(name, Parameter.Type.INTEGER))

    def get_float(self, name: str) -> float:
        return float(self._required(name, Parameter.Type.DOUBLE))

    def get_str(self, name: str) -> str:
        return str(self._required(name, Parameter.Type.STRING))

    def optional_int(self, name: str) -> int | None:
        value = self._optional(name, Parameter.Type.INTEGER)
        return None if value is None else int(value)

    def optional_float(self, name: str) -> float | None:
        value = self._optional(name, Parameter.Type.DOUBLE)
        return None if value is None else float(value)

    def optional_str(self, name: str) -> str | None:
        value = self._optional(name, Parameter.Type.STRING)
        return None if value is None else str(value)

    def optional_floats(self, name: str) -> tuple[float, ...] | None:
        value = self._optional(name, Parameter.Type.DOUBLE_ARRAY)
        return None if value is None else tuple(float(v) for v in value)

    def _spec(self, name: str) -> ParameterSpec:
        try:
            return self._specs[name]
        except KeyError:
            raise KeyError(f"parameter {name} is not in this node's table") from None

    def _required(self, name: str, kind: Parameter.Type) -> Any:
        spec = self._typed(name, kind)
        if spec.optional:
            raise TypeError(f"parameter {name} is optional: read it with an optional_* getter")
        return self._values[name]

    def _optional(self, name: str, kind: Parameter.Type) -> Any:
        spec = self._typed(name, kind)
        if not spec.optional:
            raise TypeError(f"parameter {name} has a default: read it with a get_* getter")
        return self._values[name]

    def _typed(self, name: str, kind: Parameter.Type) -> ParameterSpec:
        spec = self._spec(name)
        if spec.type != kind:
            raise TypeError(f"parameter {name} is {spec.type.name}, not {kind.name}")
        return spec


def _declare(node: Node, spec: ParameterSpec) -> Any:
    """Declare ``spec`` on ``node``; its checked value, None for an optional parameter not given."""
    try:
        declared = node.declare_parameter(spec.name, spec.default, spec.descriptor())
    except InvalidParameterTypeException as exc:
        # rclpy: "Trying to set parameter 'NAME' to 'VALUE' of type 'TYPE', expecting type ..."
        found = re.search(r"to '(.*)' of type '(\w+)'", str(exc))
        given = f"{found[1]} is of type {found[2]}" if found else str(exc)
        raise spec.error(f"{given}, must be {_TYPE_WORDS[spec.type]}") from None
    except InvalidParameterValueException as exc:
        # rclpy: "Invalid parameter value (VALUE) for parameter. Reason: ..." (the descriptor's range)
        found = re.search(r"Invalid parameter value \((.*)\) for parameter", str(exc))
        given = found[1] if found else str(exc)
        bounds = "" if spec.bounds is None else f", must be {_bounds_words(spec.bounds)}"
        raise spec.error(f"{given} is out of range{bounds}") from None
    if declared.type_ == Parameter.Type.NOT_SET:
        return None
    value = declared.value
    spec.check(value)
    return tuple(value) if spec.type == Parameter.Type.DOUBLE_ARRAY else value


def _bounds_words(bounds: tuple[float, float]) -> str:
    low, high = bounds
    return f">= {low:g}" if math.isinf(high) else f"in [{low:g}, {high:g}]"


#: The ``problem`` parameter every node has (read with :func:`problem_parameter`).
PROBLEM = ParameterSpec(
    "problem", "fig3", "the problem: a packaged example's name (fig3) or the path of a problem JSON file"
)


def problem_parameter(params: NodeParameters, name: str = PROBLEM.name) -> Problem:
    """The problem the string parameter ``name`` names (:func:`~dlgp_interfaces.problem.resolve_problem`);
    :class:`ParameterError` if there is no such problem or its file is bad."""
    value = params.get_str(name)
    try:
        return resolve_problem(value)
    except (OSError, ValueError) as exc:  # FileNotFoundError, DocumentError, unreadable JSON
        raise ParameterError(name, str(exc)) from None


def construct_node_or_exit(factory: Callable[[], N], node_name: str) -> N:
    """``factory()``; on a :class:`ParameterError`, a FATAL line on stderr naming the parameter, ROS
    shut down and ``SystemExit(EXIT_BAD_PARAMETER)``, instead of a traceback."""
    try:
        return factory()
    except ParameterError as exc:
        rclpy.logging.get_logger(node_name).fatal(f"not started: {exc}")
        rclpy.try_shutdown()
        raise SystemExit(EXIT_BAD_PARAMETER) from None
