"""rclpy messages as the text `ros2 topic echo` (ros2cli jazzy) prints, generic over types.

ros2cli turns a message into an ordered mapping of its fields (declaration order) with
`rosidl_runtime_py.message_to_ordereddict` and dumps it with PyYAML; the wheel install
has no rosidl_runtime_py, so this module reproduces that documented behaviour:

- nested messages become nested mappings; numpy scalars become Python scalars; numeric
  arrays (numpy arrays, array.array) become plain lists; a `byte` value becomes the
  character of that code;
- truncate_length (128 by default; None with `--full-length`): longer strings and bytes
  are cut and end in '...', longer arrays keep their first items and get a last item
  '...';
- `--no-arr`: each array field of a message (at any depth) prints its type instead:
  `<array type: double[9]>` (fixed size), `<sequence type: double[5], length: 3>`
  (bounded), `<sequence type: double, length: 5>` (unbounded), with the IDL names of the
  element type (`double`, `float`, `boolean`, `octet`, `uint8`, `string`, and
  `pkg/msg/Type` for messages), whatever the length, empty ones included;
- `--no-str`: strings print as `<string length: <N>>`;
- `--flow-style`: PyYAML's default flow style applied to ros2cli's mapping, which is
  built without a style of its own, so mappings stay block style and lists are inline
  (`k: [0.0, 0.0, 1.0]`, a list of messages `points: [{x: 1.0, y: 0.0, z: 0.0}]`);
- `--field a.b` on something that is not a message prints Python's str() of the value
  (what ros2cli's print() does): `0.25`, `table`, a numpy array as numpy prints it
  (`[1. 0. 0.]`), an array.array as `array('d', [1.0, 2.0])`.

Each message ends with a line `---`.
"""
import array
import sys

import numpy as np
import yaml
from rosidl_parser import definition

DEFAULT_TRUNCATE_LENGTH = 128
_ARRAYS = (list, tuple, array.array, np.ndarray)


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper, with mappings that never take the default flow style."""


def _represent_mapping(dumper, data):
    # flow_style=False: block unless inside a flow collection, as a mapping node made
    # without a style is emitted (which is how ros2cli's representer builds them).
    return dumper.represent_mapping('tag:yaml.org,2002:map', data.items(), flow_style=False)


_Dumper.add_representer(dict, _represent_mapping)


def idl_type_name(value_type):
    """The element type's name as `--no-arr` prints it."""
    if isinstance(value_type, definition.BasicType):
        return value_type.typename
    if isinstance(value_type, definition.AbstractWString):
        return 'wstring'
    if isinstance(value_type, definition.AbstractString):
        return 'string'
    if isinstance(value_type, definition.NamespacedType):
        return '/'.join(value_type.namespaced_name())
    if isinstance(value_type, definition.NamedType):
        return value_type.name
    return 'unknown'


def array_summary(value, slot_type):
    """`<array type: T[N]>` / `<sequence type: T[N], length: L>` / `<sequence type: T, length: L>`."""
    name = idl_type_name(slot_type.value_type)
    if isinstance(slot_type, definition.Array):
        return f'<array type: {name}[{slot_type.size}]>'
    if isinstance(slot_type, definition.BoundedSequence):
        return f'<sequence type: {name}[{slot_type.maximum_size}], length: {len(value)}>'
    if isinstance(slot_type, definition.UnboundedSequence):
        return f'<sequence type: {name}, length: {len(value)}>'
    return 'unknown'


def _is_message(value):
    return hasattr(value, 'get_fields_and_field_types') and hasattr(type(value), 'SLOT_TYPES')


def _convert(value, slot_type, truncate_length, no_arr, no_str):
    if isinstance(value, (bytes, bytearray)):
        codes = value if truncate_length is None else value[:truncate_length]
        return ''.join(map(chr, codes)) + ('...' if len(codes) < len(value) else '')
    if isinstance(value, str):
        if no_str:
            return f'<string length: <{len(value)}>>'
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, _ARRAYS):
        if no_arr and slot_type is not None:
            return array_summary(value, slot_type)
        kept = value if truncate_length is None else value[:truncate_length]
        items = [_convert(item, None, truncate_length, no_arr, no_str) for item in kept]
        return items + ['...'] if len(kept) < len(value) else items
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (bool, int, float)):
        return value
    if _is_message(value):
        return message_to_dict(value, truncate_length, no_arr, no_str)
    raise TypeError(f'cannot print a value of type {type(value).__name__}')


def message_to_dict(message, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False):
    """The fields of a message, in order, as plain Python values (dicts, lists, scalars)."""
    names = message.get_fields_and_field_types()
    return {name: _convert(getattr(message, name), slot_type, truncate_length, no_arr, no_str)
            for name, slot_type in zip(names, type(message).SLOT_TYPES)}


def to_yaml(message, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False, flow_style=False):
    """The YAML of a message, ending in a newline."""
    return yaml.dump(message_to_dict(message, truncate_length, no_arr, no_str), Dumper=_Dumper,
                     allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style, sort_keys=False)


def echo_text(value, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False, flow_style=False):
    """What `ros2 topic echo` prints for one message (or `--field` value), '---' included."""
    if _is_message(value):
        return to_yaml(value, truncate_length, no_arr, no_str, flow_style) + '---\n'
    return f'{value}\n---\n'
