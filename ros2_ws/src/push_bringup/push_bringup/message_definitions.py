"""Message type names, their Python classes, and the `ros2msg` schema text rosbag2 stores.

rosbag2 (jazzy, LocalMessageDefinitionSource) stores for each type the `.msg` file of
the type verbatim, then each dependency once, in sorted order, expanded depth-first:

    "\\n" + "=" * 80 + "\\n" + "MSG: pkg/Type\\n" + <that .msg file verbatim>

Dependencies are the non-primitive field types of a `.msg` file; a type without a
package belongs to the package of the file, and plain `Header` means `std_msgs/Header`
(the rosidl rule). The `.msg` files are found in `share/<pkg>/msg/` of the package
prefix given by the ament index, the way `ros2 run` finds packages (the ROS wheels
ship them under the venv's share/, our push_msgs under ros2_ws/install/push_msgs/share).
Foxglove and `mcap_ros2` parse this text to decode the CDR bytes of a bag.
"""
import importlib
import re

from push_bringup.executables import ExecutableNotFound, package_prefix

# Separator line between the definitions of a type and its dependencies.
SEPARATOR = '=' * 80

PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring', 'time', 'duration'})

# The type of a field or constant line: the first word of a line, with an optional
# array suffix ([], [N], [<=N]), followed by white space. Comment lines start with '#'
# and never match; bounded strings (`string<=5`) are primitive and need no entry.
_FIELD_TYPE = re.compile(r'(?:^|\n)[ \t\r\f\v]*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?[ \t]+')
# pkg/Type, pkg/msg/Type (also srv/ and action/ for the Python import).
_TYPE_NAME = re.compile(r'^([a-zA-Z0-9_]+)/(?:(msg|srv|action)/)?([a-zA-Z0-9_]+)$')


class UnknownMessageType(LookupError):
    """A type name that is malformed, or whose package or definition is not installed."""


def split_type_name(type_name):
    """(package, interface kind, name) of 'pkg/msg/Type' or 'pkg/Type' (kind 'msg')."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise UnknownMessageType(
            f"type '{type_name}': expected 'package/msg/Type' (or 'package/Type')")
    package, kind, name = match.groups()
    return package, kind or 'msg', name


def msg_file_text(package, name, ament_prefix_path=None):
    """The text of share/<package>/msg/<name>.msg, verbatim (line endings included)."""
    try:
        prefix = package_prefix(package, ament_prefix_path)
    except ExecutableNotFound as error:
        raise UnknownMessageType(f"type '{package}/msg/{name}': {error}") from None
    path = prefix / 'share' / package / 'msg' / f'{name}.msg'
    try:
        # newline='' keeps the bytes of the file as they are: the schema is verbatim.
        with open(path, encoding='utf-8', newline='') as stream:
            return stream.read()
    except FileNotFoundError:
        raise UnknownMessageType(
            f"type '{package}/msg/{name}': no definition {path}") from None


def msg_dependencies(text, package):
    """The sorted dependency names ('pkg/Type') of a .msg text of `package`."""
    dependencies = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        if '/' in field_type:
            dependencies.add(field_type)
        elif field_type == 'Header':
            dependencies.add('std_msgs/Header')
        else:
            dependencies.add(f'{package}/{field_type}')
    return sorted(dependencies)


def message_definition(type_name, ament_prefix_path=None):
    """The `ros2msg` schema text of a message type 'pkg/msg/Type', as rosbag2 writes it."""
    package, kind, name = split_type_name(type_name)
    if kind != 'msg':
        raise UnknownMessageType(
            f"type '{type_name}': only message types (pkg/msg/Type) have a .msg definition")
    seen = set()

    def expand(package, name):
        text = msg_file_text(package, name, ament_prefix_path)
        parts = [text]
        for dependency in msg_dependencies(text, package):
            if dependency in seen:
                continue
            seen.add(dependency)
            dep_package, _, dep_name = split_type_name(dependency)
            parts.append(f'\n{SEPARATOR}\nMSG: {dependency}\n')
            parts.append(expand(dep_package, dep_name))
        return ''.join(parts)

    return expand(package, name)


def import_message_type(type_name):
    """The Python class of 'pkg/msg/Type' (or srv/action types' internal messages)."""
    package, kind, name = split_type_name(type_name)
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ImportError as error:
        raise UnknownMessageType(
            f"type '{type_name}' is not installed (no Python module {package}.{kind}: {error})"
        ) from None
    message_class = getattr(module, name, None)
    if message_class is None and '_' in name:
        message_class = _internal_message(module, name)
    if message_class is None or not hasattr(message_class, 'get_fields_and_field_types'):
        raise UnknownMessageType(
            f"type '{type_name}' is not installed (module {package}.{kind} has no message {name})")
    return message_class


def _internal_message(module, name):
    """The class of a service or action internal type, e.g. ResetScene_Request or
    ExecutePush_FeedbackMessage (the types of hidden topics such as /x/_action/feedback):
    the generated Python nests them, e.g. ExecutePush.Impl.FeedbackMessage,
    ExecutePush.Impl.SendGoalService.Request."""
    interface, *parts = name.split('_')
    value = getattr(module, interface, None)
    for part in parts:
        impl = getattr(value, 'Impl', None)
        value = (getattr(value, part, None) or getattr(impl, part, None)
                 or getattr(impl, part + 'Service', None))
    return value


def type_name_of(message_class):
    """'pkg/msg/Type' of a message class (e.g. geometry_msgs.msg.PointStamped)."""
    module = message_class.__module__.split('.')
    return f'{module[0]}/{module[1]}/{message_class.__name__}'
