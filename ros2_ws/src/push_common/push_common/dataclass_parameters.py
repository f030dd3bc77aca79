"""A configuration dataclass as ROS parameters, and back.

Each field of a configuration dataclass (e.g. push_planner's PlannerConfig) becomes a
declared, read-only parameter `PREFIX.FIELD` of the node that uses it. Its descriptor's
description is the field's comment in the dataclass's source (units and reasons are
written there once), and its range is the class's `RANGES` entry, if any. The same
mapping reads a parameter file's values for code that runs without a node (the
evaluation's `--config FILE`).

A class may keep fields out (`NOT_PARAMETERS`, with its reason beside it): values that
are conventions between packages rather than settings, such as the sim's colours, which
perception segments by.

ROS parameters have no null: an optional number (`float | None`) is given as a negative
value, meaning None (the description says so). Enum fields take their values (strings).
"""
from __future__ import annotations

import dataclasses
import enum
import inspect
import math
import re
import typing

NONE_VALUE = -1.0        # an optional number's "None" as a parameter value


class ParameterError(ValueError):
    """A parameter value the configuration does not accept (the message names it)."""


def field_comments(cls) -> dict:
    """{field name: its comment} from the class's source: the comment lines right above
    the field and a comment at the end of its line. {} if the source is not available."""
    try:
        lines = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):
        return {}
    comments, pending = {}, []
    for line in lines[1:]:
        stripped = line.strip()
        if stripped.startswith('#'):
            pending.append(stripped.lstrip('#:').strip())      # '#' and Sphinx's '#:'
            continue
        field = re.match(r'    (\w+)\s*:', line)        # a field at the class body's indent
        if field:
            trailing = line.split('#', 1)[1].lstrip(':').strip() if '#' in line else ''
            comments[field.group(1)] = ' '.join(pending + ([trailing] if trailing else []))
        pending = []
    return comments


def check_ranges(config):
    """Return `config` if every field named in its class's RANGES is a number within
    its (low, high), or None (an optional one switched off); else raise ValueError
    naming the first that is not."""
    for name, (low, high) in type(config).RANGES.items():
        value = getattr(config, name)
        if value is None:
            continue
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and low <= value <= high):
            raise ValueError(f'{name}: {value!r}, expected a number in [{low:g}, {high:g}]')
    return config


def parameter_fields(cls):
    """The dataclass fields that are parameters (all but cls.NOT_PARAMETERS)."""
    excluded = set(getattr(cls, 'NOT_PARAMETERS', ()))
    return [field for field in dataclasses.fields(cls) if field.name not in excluded]


def _field_kind(cls, field):
    """(python type of the parameter value, optional?) of a dataclass field."""
    hints = typing.get_type_hints(cls)
    hint = hints[field.name]
    args = typing.get_args(hint)
    optional = type(None) in args
    if optional:
        hint = next(a for a in args if a is not type(None))
    return hint, optional


def to_parameter_value(value, hint, optional):
    if value is None and optional:
        return NONE_VALUE
    if isinstance(value, enum.Enum):
        return value.value
    if hint is float:
        return float(value)
    return value


def from_parameter_value(name, value, hint, optional):
    """The field's value from a parameter value; ValueError naming the field otherwise."""
    if optional and isinstance(value, (int, float)) and not isinstance(value, bool) and value < 0:
        return None
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        try:
            return hint(value)
        except ValueError:
            raise ValueError(f'{name}: {value!r}, expected one of {[m.value for m in hint]}') from None
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f'{name}: {value!r}, expected true or false')
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f'{name}: {value!r}, expected an integer')
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f'{name}: {value!r}, expected a finite number')
        return float(value)
    return value


def config_from_values(cls, values: dict, prefix: str = ''):
    """An instance of `cls` from {field or PREFIX.FIELD: value} (missing fields keep
    their defaults); ValueError naming an unknown or bad field, or the class's own
    validation error."""
    names = {f.name: f for f in parameter_fields(cls)}
    kwargs = {}
    for key, value in values.items():
        name = key[len(prefix) + 1:] if prefix and key.startswith(prefix + '.') else key
        if name not in names:
            raise ValueError(f'{key}: not a parameter of {cls.__name__}; known: {sorted(names)}')
        hint, optional = _field_kind(cls, names[name])
        kwargs[name] = from_parameter_value(f'{prefix}.{name}' if prefix else name, value, hint, optional)
    config = cls(**kwargs)
    if hasattr(config, 'validate'):
        config.validate()
    return config


def parameter_defaults(cls, prefix: str) -> dict:
    """{PREFIX.FIELD: default value as a parameter} of every field."""
    defaults = cls()
    out = {}
    for field in parameter_fields(cls):
        hint, optional = _field_kind(cls, field)
        out[f'{prefix}.{field.name}'] = to_parameter_value(getattr(defaults, field.name), hint, optional)
    return out


def declare_config(node, cls, prefix: str, writable=()):
    """Declare every field of `cls` as a read-only parameter `PREFIX.FIELD` of `node`
    (description from the source's comments, range from cls.RANGES) and return the
    instance the parameters give (ValueError naming a bad one). The fields named in
    `writable` may be set while the node runs (the node applies them: see
    `config_with_parameters`)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    comments = field_comments(cls)
    ranges = getattr(cls, 'RANGES', {})
    values = {}
    for name, default in parameter_defaults(cls, prefix).items():
        field = name[len(prefix) + 1:]
        hint, optional = _field_kind(cls, next(f for f in dataclasses.fields(cls) if f.name == field))
        description = comments.get(field, f'{cls.__name__}.{field}')
        if optional:
            description += ' (a negative value: none)'
        descriptor = ParameterDescriptor(description=description, read_only=field not in writable)
        if field in ranges and not optional:
            low, high = ranges[field]
            if hint is int:
                descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
            elif hint is float:
                descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high))]
        try:
            values[name] = node.declare_parameter(name, default, descriptor).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as error:
            raise ParameterError(f'{name}: {error}') from None
    try:
        return config_from_values(cls, values, prefix)
    except ValueError as error:
        raise ParameterError(f'{prefix}.{error}' if not str(error).startswith(prefix) else str(error)) from None


def config_with_parameters(config, parameters, prefix: str):
    """`config` with the values of those `parameters` (rclpy Parameters) named
    PREFIX.FIELD; ValueError naming a bad value (the class's own validation included).
    Other parameters are ignored."""
    cls = type(config)
    values = {f'{prefix}.{field.name}': to_parameter_value(getattr(config, field.name), *_field_kind(cls, field))
              for field in parameter_fields(cls)}
    values.update({parameter.name: parameter.value for parameter in parameters if parameter.name in values})
    return config_from_values(cls, values, prefix)


def load_parameter_file(path, node_names=None) -> dict:
    """{node name: {parameter: value}} from a ROS 2 parameter file (`NODE:
    ros__parameters: {...}` per node); ValueError naming the file and what is wrong,
    including a node not in `node_names` (if given)."""
    import pathlib
    import yaml
    path = pathlib.Path(path)
    try:
        document = yaml.safe_load(path.read_text()) or {}
    except OSError as error:
        raise ValueError(f'{path}: cannot read it ({error.strerror})') from None
    except yaml.YAMLError as error:
        raise ValueError(f'{path}: not valid YAML ({error})') from None
    if not isinstance(document, dict):
        raise ValueError(f'{path}: expected a mapping of node names to ros__parameters')
    config = {}
    for node, section in document.items():
        node = str(node).lstrip('/')
        if node_names is not None and node not in node_names:
            raise ValueError(f'{path}: unknown node {node!r}; the nodes are {list(node_names)}')
        if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
            raise ValueError(f'{path}: {node}: expected a single key ros__parameters')
        parameters = section['ros__parameters'] or {}
        if not isinstance(parameters, dict):
            raise ValueError(f'{path}: {node}.ros__parameters: expected a mapping of parameter names to values')
        config[node] = dict(parameters)
    return config


def config_from_file(cls, path, node: str, prefix: str):
    """An instance of `cls` from node `node`'s PREFIX.* parameters in a parameter file
    (its other parameters are the node's own, not the configuration's)."""
    parameters = load_parameter_file(path).get(node, {})
    try:
        return config_from_values(cls, {k: v for k, v in parameters.items() if k.startswith(prefix + '.')}, prefix)
    except ValueError as error:
        raise ValueError(f'{path}: {node}: {error}') from None


def plain_config(config) -> dict:
    """A configuration dataclass as JSON-ready values (enums by value, tuples as lists):
    what a result file records as the configuration it ran with."""
    return {k: (v.value if hasattr(v, 'value') else list(v) if isinstance(v, tuple) else v)
            for k, v in dataclasses.asdict(config).items()}
