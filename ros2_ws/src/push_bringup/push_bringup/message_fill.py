"""Fill an rclpy message from the YAML values a user types on the command line.

`ros2 topic pub`, `ros2 service call` and `ros2 action send_goal` take their message as
YAML (`'{target_position: {x: 0.1, y: -0.2}, target_rotation: 3.14}'`); ros2cli fills
the message with rosidl_runtime_py's set_message_fields, which the wheel install lacks.
This is the same contract, with errors that name the field:

- a mapping sets the fields it names (the others keep their defaults); nested messages
  take mappings, sequences of messages take lists of mappings;
- numbers convert as the field's Python type does (an integer for a float64 field is
  fine; a float for an integer field, a string for a number, or a number out of range
  is an error naming the field and its type);
- with expand_header_auto, a `std_msgs/Header` field given `auto` gets the current
  time as its stamp; with expand_time_now, a `builtin_interfaces/Time` field given
  `now` does: the returned setters put the time in when the message is sent.
"""
import array
import functools
import importlib

import numpy as np
import yaml
from rosidl_parser import definition

from push_bringup.message_yaml import idl_type_name


class MessageFieldError(ValueError):
    """A value that does not fit the message: the text names the field."""


def parse_values(text, what='values'):
    """The mapping of a YAML text (empty: {}), or MessageFieldError saying what is wrong."""
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as error:
        raise MessageFieldError(f'{what}: not valid YAML: {error}') from None
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise MessageFieldError(f'{what}: expected a YAML mapping of field names to values, got {text!r}')
    return values


def _type_name(message):
    module = type(message).__module__.split('.')
    return f'{module[0]}/{module[1]}/{type(message).__name__}'


def _message_class(slot_type):
    module = importlib.import_module('.'.join(slot_type.namespaces))
    return getattr(module, slot_type.name)


def _scalar(value, slot_type, path):
    """A Python value for a basic or string field, or MessageFieldError."""
    name = idl_type_name(slot_type)
    if isinstance(slot_type, definition.AbstractGenericString):
        if isinstance(value, (dict, list)):
            raise MessageFieldError(f'{path}: expected a string, got {value!r}')
        return value if isinstance(value, str) else str(value)
    if name == 'boolean':
        if not isinstance(value, bool):
            raise MessageFieldError(f'{path}: expected true or false (boolean), got {value!r}')
        return value
    if name in ('float', 'double'):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageFieldError(f'{path}: expected a number ({name}), got {value!r}')
        return float(value)
    if name == 'octet':
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 256:
            return bytes([value])
        if isinstance(value, (bytes, str)) and len(value) == 1:
            return value.encode() if isinstance(value, str) else value
        raise MessageFieldError(f'{path}: expected a byte (0..255), got {value!r}')
    if isinstance(value, bool) or not isinstance(value, int):
        raise MessageFieldError(f'{path}: expected an integer ({name}), got {value!r}')
    bits = int(''.join(c for c in name if c.isdigit()) or 8)     # char: uint8
    low, high = (0, 2 ** bits - 1) if name.startswith('uint') or name == 'char' else (-2 ** (bits - 1), 2 ** (bits - 1) - 1)
    if not low <= value <= high:
        raise MessageFieldError(f'{path}: {value} is out of range for {name} [{low}, {high}]')
    return value


def _sequence(value, slot_type, current, path, fill):
    if not isinstance(value, list):
        raise MessageFieldError(f'{path}: expected a list, got {value!r}')
    if isinstance(slot_type, definition.Array) and len(value) != slot_type.size:
        raise MessageFieldError(f'{path}: expected {slot_type.size} values, got {len(value)}')
    if isinstance(slot_type, definition.BoundedSequence) and len(value) > slot_type.maximum_size:
        raise MessageFieldError(f'{path}: at most {slot_type.maximum_size} values, got {len(value)}')
    element = slot_type.value_type
    if isinstance(element, definition.NamespacedType):
        element_class = _message_class(element)
        items = []
        for index, item in enumerate(value):
            message = element_class()
            fill(message, item, f'{path}[{index}]')
            items.append(message)
        return items
    items = [_scalar(item, element, f'{path}[{index}]') for index, item in enumerate(value)]
    if isinstance(current, array.array):
        return array.array(current.typecode, items)
    if isinstance(current, np.ndarray):
        return np.array(items, dtype=current.dtype)
    return items


def fill_message(message, values, expand_header_auto=False, expand_time_now=False, path=''):
    """Set the fields of `message` from the mapping `values`; return the stamp setters
    (callables taking a builtin_interfaces/Time) for `auto` headers and `now` times."""
    setters = []

    def fill(message, values, path):
        if not isinstance(values, dict):
            raise MessageFieldError(f'{path or "message"}: expected a mapping of the fields of '
                                    f'{_type_name(message)}, got {values!r}')
        fields = message.get_fields_and_field_types()
        slots = dict(zip(fields, type(message).SLOT_TYPES))
        for name, value in values.items():
            where = f'{path}.{name}' if path else str(name)
            if name not in slots:
                raise MessageFieldError(f"{where}: {_type_name(message)} has no field '{name}' "
                                        f"(fields: {', '.join(fields)})")
            slot_type = slots[name]
            current = getattr(message, name)
            if isinstance(slot_type, definition.AbstractNestedType):
                value = _sequence(value, slot_type, current, where, fill)
            elif isinstance(slot_type, definition.NamespacedType):
                qualified = '/'.join(slot_type.namespaced_name())
                if expand_header_auto and qualified == 'std_msgs/msg/Header' and value == 'auto':
                    setters.append(functools.partial(setattr, current, 'stamp'))
                    continue
                if expand_time_now and qualified == 'builtin_interfaces/msg/Time' and value == 'now':
                    setters.append(functools.partial(setattr, message, name))
                    continue
                fill(current, value, where)
                continue
            else:
                value = _scalar(value, slot_type, where)
            try:
                setattr(message, name, value)
            except (AssertionError, TypeError, ValueError) as error:
                raise MessageFieldError(f'{where}: {value!r} does not fit {idl_type_name(slot_type)}: '
                                        f'{error}') from None

    fill(message, values, path)
    return setters
