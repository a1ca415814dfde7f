"""Node parameters from a table: descriptors, "not given" apart from every value, checks naming the parameter.

In-process nodes on their own rclpy context; overrides stand for ``-p name:=value``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import pytest
import rclpy
from dlgp_interfaces.ros.parameters import INT64_MAX, NodeParameters, ParameterError, ParameterSpec
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

TABLE = (
    ParameterSpec("rate", 30.0, "a rate (Hz)", (0.1, 1000.0)),
    ParameterSpec("every", 1, "steps per message", (1, math.inf)),
    ParameterSpec("enabled", True, "whether it runs"),
    ParameterSpec("mode", "problem", "where the pose comes from", choices=("problem", "board")),
    ParameterSpec("position", Parameter.Type.DOUBLE_ARRAY, "a point in world (m)", length=3),
    ParameterSpec("fovy", Parameter.Type.DOUBLE, "field of view (deg)", (1.0, 170.0)),
    ParameterSpec("width", Parameter.Type.INTEGER, "image width (px)", (8, 8192)),
    ParameterSpec("path", Parameter.Type.STRING, "output file"),
)


@pytest.fixture
def context() -> Iterator[Context]:
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def node_with(context: Context, **given: object) -> Node:
    """A node given ``given`` as its parameter overrides (what ``-p name:=value`` makes)."""
    overrides = [Parameter(name, value=value) for name, value in given.items()]
    return Node("params_test", context=context, parameter_overrides=overrides, start_parameter_services=False)


def declare(context: Context, specs: Sequence[ParameterSpec] = TABLE, **given: object) -> NodeParameters:
    return NodeParameters(node_with(context, **given), specs)


def test_defaults_and_unset_optionals(context: Context) -> None:
    params = declare(context)
    assert params.get_float("rate") == 30.0 and params.get_int("every") == 1
    assert params.get_bool("enabled") is True and params.get_str("mode") == "problem"
    for name in ("position", "fovy", "width", "path"):
        assert not params.is_given(name)
    assert params.optional_floats("position") is None and params.optional_float("fovy") is None
    assert params.optional_int("width") is None and params.optional_str("path") is None


def test_given_values_are_read_back_typed(context: Context) -> None:
    params = declare(
        context, rate=1000.0, every=3, enabled=False, mode="board", position=[0.5, 0.0, 1.2], fovy=170.0,
        width=8, path="out.mp4",
    )  # fmt: skip
    assert params.get_float("rate") == 1000.0 and params.get_int("every") == 3
    assert params.get_bool("enabled") is False and params.get_str("mode") == "board"
    assert params.optional_floats("position") == (0.5, 0.0, 1.2)
    assert params.optional_float("fovy") == 170.0 and params.optional_int("width") == 8  # ends included
    assert params.optional_str("path") == "out.mp4"
    assert all(params.is_given(n) for n in ("position", "fovy", "width", "path"))


def test_every_parameter_has_a_read_only_descriptor_with_type_and_range(context: Context) -> None:
    node = node_with(context)
    params = NodeParameters(node, TABLE)
    rate, every, position, width = (
        node.describe_parameter(n) for n in ("rate", "every", "position", "width")
    )
    assert rate.type == Parameter.Type.DOUBLE.value and rate.description == "a rate (Hz)" and rate.read_only
    (fp,) = rate.floating_point_range
    assert (fp.from_value, fp.to_value, fp.step) == (0.1, 1000.0, 0.0)
    (ir,) = every.integer_range
    assert (ir.from_value, ir.to_value) == (1, INT64_MAX)  # no upper bound
    assert (
        position.type == Parameter.Type.DOUBLE_ARRAY.value
        and "3 finite numbers" in position.additional_constraints
    )
    assert "optional" in position.additional_constraints
    assert width.type == Parameter.Type.INTEGER.value and width.integer_range[0].to_value == 8192
    assert all(node.describe_parameter(s.name).read_only for s in params.specs)


@pytest.mark.parametrize(
    ("name", "value", "says"),
    [
        ("rate", 0.05, "0.05 is out of range, must be in [0.1, 1000]"),
        ("rate", 1e6, "out of range"),
        ("rate", math.nan, "out of range"),
        ("rate", 30, "30 is of type INTEGER, must be a floating-point number"),
        ("every", 0, "0 is out of range, must be >= 1"),
        ("mode", "sky", "'sky' is not one of problem, board"),
        ("position", [0.5, 0.0], "has 2 numbers, needs 3"),
        ("position", [0.5, math.inf, 1.0], "is not finite"),
        ("position", [1, 2, 3], "must be a list of floating-point numbers"),
        ("fovy", 171.0, "out of range, must be in [1, 170]"),
        ("width", 4, "4 is out of range, must be in [8, 8192]"),
        ("path", "", "empty"),
    ],
)
def test_a_bad_value_is_a_parameter_error_naming_it(
    context: Context, name: str, value: object, says: str
) -> None:
    with pytest.raises(ParameterError) as error:
        declare(context, **{name: value})
    assert error.value.name == name
    assert str(error.value).startswith(f"parameter {name}: ") and says in str(error.value), str(error.value)
    assert error.value.reason.endswith(next(s.description for s in TABLE if s.name == name))


def test_an_unbounded_double_must_still_be_finite(context: Context) -> None:
    table = (ParameterSpec("timeout", 0.2, "a timeout (s)", (0.0, math.inf)),)
    assert declare(context, table, timeout=1e9).get_float("timeout") == 1e9
    with pytest.raises(ParameterError, match="timeout: inf is not finite"):
        declare(context, table, timeout=math.inf)


def test_the_table_is_checked() -> None:
    with pytest.raises(ValueError, match="out of range"):
        ParameterSpec("rate", 0.0, "a rate (Hz)", (0.1, 10.0))  # a default outside its own range
    with pytest.raises(TypeError, match="bounds"):
        ParameterSpec("name", "x", "a string", (0.0, 1.0))
    with pytest.raises(TypeError, match="length"):
        ParameterSpec("rate", 1.0, "a rate", length=3)


def test_getter_of_the_wrong_kind_is_a_type_error(context: Context) -> None:
    params = declare(context)
    with pytest.raises(TypeError, match="DOUBLE, not INTEGER"):
        params.get_int("rate")
    with pytest.raises(TypeError, match="optional"):
        params.get_float("fovy")
    with pytest.raises(TypeError, match="has a default"):
        params.optional_float("rate")
    with pytest.raises(KeyError):
        params.get_float("nope")
