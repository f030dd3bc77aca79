"""rclpy messages as the YAML `ros2 topic echo` prints, generic over message classes.

The message becomes a mapping of its fields in declaration order (the order of
`get_fields_and_field_types()`), nested messages become nested mappings, and the
whole is dumped as block YAML by PyYAML (what ros2cli does too): nested fields indented
two spaces, sequences under their key not indented, strings quoted only where YAML
needs it. With a truncate length (128 by default, as ros2cli), longer strings and
bytes are cut and end in '...', and longer arrays keep their first items and end in
an item '...' (printed `- '...'`).

rclpy hands out numpy arrays for fixed-size numeric arrays, array.array for numeric
sequences, and bytes for `byte` fields: all become plain lists and Python scalars, so
the YAML carries no Python tags.
"""
import array
import sys

import numpy as np
import yaml

DEFAULT_TRUNCATE_LENGTH = 128


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper: plain mappings, lists and scalars only."""


def _convert(value, truncate_length, no_arr, no_str):
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_dict(value, truncate_length, no_arr, no_str)
    if isinstance(value, (bytes, bytearray)):
        # As ros2cli: each byte becomes the character of that code.
        if truncate_length is not None and len(value) > truncate_length:
            return ''.join(map(chr, value[:truncate_length])) + '...'
        return ''.join(map(chr, value))
    if isinstance(value, str):
        if no_str:
            return '<string length: <{}>>'.format(len(value))
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        if no_arr and len(value) > 0:
            return '<sequence type: {}, length: {}>'.format(_element_type_name(value), len(value))
        items = value.tolist() if isinstance(value, np.ndarray) else list(value)
        if truncate_length is not None and len(items) > truncate_length:
            return [_convert(v, truncate_length, no_arr, no_str) for v in items[:truncate_length]] + ['...']
        return [_convert(v, truncate_length, no_arr, no_str) for v in items]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _element_type_name(value):
    if isinstance(value, np.ndarray):
        return str(value.dtype)
    if isinstance(value, array.array):
        return value.typecode
    return type(value[0]).__name__


def message_to_dict(message, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False):
    """The fields of a message, in order, as plain Python values (dicts, lists, scalars)."""
    return {name: _convert(getattr(message, name), truncate_length, no_arr, no_str)
            for name in message.get_fields_and_field_types()}


def to_yaml(value, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False, flow_style=False):
    """Block YAML of a message (or of any field value), ending in a newline."""
    data = _convert(value, truncate_length, no_arr, no_str)
    return yaml.dump(data, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style, sort_keys=False)


def echo_text(value, truncate_length=DEFAULT_TRUNCATE_LENGTH, no_arr=False, no_str=False, flow_style=False):
    """What `ros2 topic echo` prints for one message (or field): the YAML, then '---'.

    A field that is not a message (`--field point.x`) is printed as its value, as ros2cli
    does, rather than as a YAML document."""
    if hasattr(value, 'get_fields_and_field_types'):
        return to_yaml(value, truncate_length, no_arr, no_str, flow_style) + '---\n'
    return f'{_convert(value, truncate_length, no_arr, no_str)}\n---\n'
