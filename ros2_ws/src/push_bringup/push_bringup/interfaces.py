"""Interface types (messages, services, actions) as `ros2 interface list|show` sees them.

The installed interfaces are the ament index resource `rosidl_interfaces`: one file per
package listing `msg/X.msg`, `msg/X.idl`, `srv/Y.srv`, `action/Z.action`, ...; their
definitions are share/<pkg>/<kind>/<Name>.<kind> (the wheels and push_msgs ship them).

`show_lines` follows ros2cli jazzy's `interface show`: the definition of the type as
written (comments and blank lines kept, unless no_comments), and under each field of a
message type that type's definition, indented one tab per level, without its comments
and blank lines (unless all_comments). A field's type without a package belongs to the
package of the file; `Header` is std_msgs/Header (the rosidl rule).
"""
import importlib
import os
import re
from pathlib import Path

from push_bringup.executables import ExecutableNotFound, package_prefix
from push_bringup.message_definitions import PRIMITIVE_TYPES

KINDS = ('msg', 'srv', 'action')
_SEPARATOR = '---'
# The type token of a field or constant line: the first word, an optional bound
# (string<=5) and array suffix ([], [N], [<=N]).
_FIELD = re.compile(r'^\s*([A-Za-z][A-Za-z0-9_/]*)(<=\d+)?(\[[^\]]*\])?\s+\S')


class UnknownInterface(LookupError):
    """A malformed interface name, or one that is not installed."""


def split_interface_name(type_name, kinds=KINDS):
    """(package, kind, name) of 'pkg/kind/Name'."""
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] not in kinds or not all(parts):
        raise UnknownInterface(f"Invalid name '{type_name}'. Expected three parts separated by '/' "
                               f"(package/{'|'.join(kinds)}/Name)")
    return tuple(parts)


def installed_interfaces(ament_prefix_path=None):
    """{kind: sorted ['pkg/kind/Name', ...]} of every package on AMENT_PREFIX_PATH."""
    search = ament_prefix_path if ament_prefix_path is not None else os.environ.get('AMENT_PREFIX_PATH', '')
    found = {kind: set() for kind in KINDS}
    seen_packages = set()
    for prefix in filter(None, search.split(os.pathsep)):
        index = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'rosidl_interfaces'
        if not index.is_dir():
            continue
        for resource in index.iterdir():
            if resource.name in seen_packages:
                continue        # the first prefix that has a package wins, as for ros2 run
            seen_packages.add(resource.name)
            for entry in resource.read_text().split():
                kind, _, file_name = entry.partition('/')
                if kind in found and '.' in file_name:
                    found[kind].add(f'{resource.name}/{kind}/{file_name.rsplit(".", 1)[0]}')
    return {kind: sorted(names) for kind, names in found.items()}


def interface_path(type_name):
    """The definition file of 'pkg/kind/Name'."""
    package, kind, name = split_interface_name(type_name)
    try:
        prefix = package_prefix(package)
    except ExecutableNotFound:
        raise UnknownInterface(f"Unknown package '{package}'") from None
    path = prefix / 'share' / package / kind / f'{name}.{kind}'
    if not path.is_file():
        raise UnknownInterface(f"Could not find the interface '{path}'")
    return path


def import_interface(type_name, kind):
    """The Python class of a 'pkg/<kind>/Name' interface (a service or an action class)."""
    package, found_kind, name = split_interface_name(type_name, kinds=(kind,))
    try:
        module = importlib.import_module(f'{package}.{found_kind}')
    except ImportError:
        raise UnknownInterface(f"The passed {dict(srv='service', action='action').get(kind, kind)} type "
                               f"'{type_name}' is not installed (no Python module {package}.{kind})") from None
    interface = getattr(module, name, None)
    needed = {'srv': ('Request', 'Response'), 'action': ('Goal', 'Result', 'Feedback')}.get(kind, ())
    if interface is None or not all(hasattr(interface, part) for part in needed):
        raise UnknownInterface(f"'{type_name}' is not a {dict(srv='service', action='action')[kind]} type "
                               f'installed here (module {package}.{kind} has no {name})')
    return interface


def _strip_comment(line):
    """The line without its comment ('#' outside quotes), right-stripped."""
    quote = None
    for index, char in enumerate(line):
        if quote:
            quote = None if char == quote else quote
        elif char in '"\'':
            quote = char
        elif char == '#':
            return line[:index].rstrip()
    return line.rstrip()


def nested_type(line, package):
    """'pkg/msg/Type' of a field line whose type is a message, else None."""
    text = _strip_comment(line)
    match = _FIELD.match(text)
    if not match or text.strip() == _SEPARATOR:
        return None
    field_type = match.group(1)
    if field_type in PRIMITIVE_TYPES:
        return None
    if field_type == 'Header':
        return 'std_msgs/msg/Header'
    if '/' in field_type:
        parts = field_type.split('/')
        return f'{parts[0]}/msg/{parts[-1]}'
    return f'{package}/msg/{field_type}'


def show_lines(type_name, all_comments=False, no_comments=False):
    """The lines `ros2 interface show` prints for a type."""
    lines = []

    def show(name, comments, level):
        package = name.split('/')[0]
        with open(interface_path(name), encoding='utf-8') as stream:
            for raw in stream:
                raw = raw.rstrip()
                text = raw if comments else _strip_comment(raw).strip()
                if not comments and not text:
                    continue
                lines.append('\t' * level + text if text else '')
                nested = nested_type(raw, package)
                if nested:
                    show(nested, all_comments, level + 1)

    show(type_name, not no_comments, 0)
    return lines
