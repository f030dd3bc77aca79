"""Every interface type of push_msgs, and sample messages with every field set."""
import importlib
from pathlib import Path

from ament_index_python.packages import get_package_share_directory


def push_msgs_types():
    """All message types push_msgs defines, including those inside actions and services."""
    share = Path(get_package_share_directory('push_msgs'))
    types = []
    for kind, parts in (('msg', ('',)), ('action', ('_Goal', '_Result', '_Feedback')),
                        ('srv', ('_Request', '_Response'))):
        module = importlib.import_module(f'push_msgs.{kind}')
        for path in sorted((share / kind).glob(f'*.{kind}')):
            base = getattr(module, path.stem)
            for part in parts:
                types.append(getattr(base, part[1:]) if part else base)
    return types


def type_name(msg_type):
    return f'{msg_type.__module__.split(".")[0]}/{msg_type.__name__}'


def _sample_value(field_type, seed):
    """A non-default value of a rosidl field type string."""
    if field_type.startswith('sequence<'):
        inner = field_type[len('sequence<'):-1].split(',')[0]
        return [_sample_value(inner, seed + i) for i in range(2)]
    if '[' in field_type:  # fixed-size array, e.g. double[9]
        inner, size = field_type[:-1].split('[')
        return [_sample_value(inner, seed + i) for i in range(int(size))]
    if field_type in ('double', 'float'):
        return 0.25 * (seed + 1)
    if field_type == 'boolean':
        return True
    if field_type in ('octet', 'uint8', 'char'):
        return (seed * 7 + 3) % 250
    if field_type.startswith(('int', 'uint')):
        return seed * 11 + 5
    if field_type.startswith('string'):
        return f'value {seed}'
    return fill_message(_resolve(field_type)(), seed)


def _resolve(name):
    package, type_ = name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), type_)


def fill_message(msg, seed=1):
    """Set every field of msg (recursively) to a non-default value derived from seed."""
    for i, (field, field_type) in enumerate(msg.get_fields_and_field_types().items()):
        value = _sample_value(field_type, seed + i)
        if field_type == 'sequence<uint8>' or field_type == 'sequence<octet>':
            value = bytes(value) if field_type.endswith('octet>') else value
        setattr(msg, field, value)
    return msg
