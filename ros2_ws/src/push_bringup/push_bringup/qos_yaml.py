"""QoS profiles as rosbag2 (jazzy) stores them: the `offered_qos_profiles` YAML, both ways.

A bag keeps, per topic, the QoS its publishers offered while it was recorded, so that a
player can offer the same again: above all durability, without which transient-local
topics (camera info, episode state) stop latching for late subscribers. The text is a
YAML sequence, one entry per publisher, in the form rosbag2's yaml-cpp emitter writes
(metadata version 9: policies as strings, durations as {sec, nsec}):

    - history: unknown
      depth: 0
      reliability: reliable
      durability: transient_local
      deadline:
        sec: 9223372036
        nsec: 854775807
      ...
      avoid_ros_namespace_conventions: false

(Fast DDS does not tell a subscriber the history of a publisher: rclpy reports
`unknown`/0 for it, and so does rosbag2.)
"""
import yaml
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

# rmw's "infinite" duration, as {sec, nsec} and in nanoseconds.
INFINITE_SEC, INFINITE_NSEC = 9223372036, 854775807
INFINITE_NS = INFINITE_SEC * 10**9 + INFINITE_NSEC
# The depth a player offers, as rosbag2 does: publishers do not report theirs.
PLAYBACK_DEPTH = 10

_POLICIES = (('history', HistoryPolicy), ('reliability', ReliabilityPolicy),
             ('durability', DurabilityPolicy), ('liveliness', LivelinessPolicy))
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
# The keys in the order rosbag2 writes them.
_KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
         'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


class QosYamlError(ValueError):
    """offered_qos_profiles text that is not a sequence of QoS profiles."""


def _policy_name(value):
    # rmw's names (rmw_qos_*_policy_to_str) are the enum names in lower case.
    return value.name.lower()


def _duration_dict(duration):
    nanoseconds = duration.nanoseconds
    return {'sec': nanoseconds // 10**9, 'nsec': nanoseconds % 10**9}


def profile_to_dict(profile):
    """The rosbag2 (version 9) dictionary of an rclpy QoSProfile, keys in rosbag2's order."""
    values = {
        'history': _policy_name(profile.history),
        'depth': int(profile.depth),
        'reliability': _policy_name(profile.reliability),
        'durability': _policy_name(profile.durability),
        'deadline': _duration_dict(profile.deadline),
        'lifespan': _duration_dict(profile.lifespan),
        'liveliness': _policy_name(profile.liveliness),
        'liveliness_lease_duration': _duration_dict(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }
    return {key: values[key] for key in _KEYS}


def profiles_to_yaml(profiles):
    """offered_qos_profiles text of rclpy QoSProfiles (block YAML, no final newline)."""
    if not profiles:
        return '[]'
    lines = []
    for profile in profiles:
        for index, (key, value) in enumerate(profile_to_dict(profile).items()):
            lead = '- ' if index == 0 else '  '
            if isinstance(value, dict):
                lines.append(f'{lead}{key}:')
                lines.extend(f'    {k}: {v}' for k, v in value.items())
            elif isinstance(value, bool):
                lines.append(f'{lead}{key}: {str(value).lower()}')
            else:
                lines.append(f'{lead}{key}: {value}')
    return '\n'.join(lines)


def _policy(enum, value, key):
    # Versions before 9 wrote the policies as integers.
    try:
        return enum(value) if isinstance(value, int) else enum[str(value).upper()]
    except (KeyError, ValueError):
        allowed = ', '.join(member.name.lower() for member in enum)
        raise QosYamlError(f'offered_qos_profiles: {key} {value!r} is not one of {allowed}') from None


def _duration(value, key):
    try:
        nanoseconds = int(value['sec']) * 10**9 + int(value['nsec'])
    except (TypeError, KeyError, ValueError):
        raise QosYamlError(f'offered_qos_profiles: {key} must be {{sec, nsec}}, got {value!r}') from None
    return Duration(nanoseconds=nanoseconds)


def profiles_from_yaml(text):
    """rclpy QoSProfiles of an offered_qos_profiles text ('' or '[]': none)."""
    try:
        entries = yaml.safe_load(text) if text and text.strip() else []
    except yaml.YAMLError as error:
        raise QosYamlError(f'offered_qos_profiles is not YAML: {error}') from None
    if entries is None:
        entries = []
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise QosYamlError('offered_qos_profiles must be a YAML sequence of mappings')
    profiles = []
    for entry in entries:
        kwargs = {key: _policy(enum, entry[key], key) for key, enum in _POLICIES if key in entry}
        kwargs.update({key: _duration(entry[key], key) for key in _DURATIONS if key in entry})
        kwargs['depth'] = int(entry.get('depth', 0))
        kwargs['avoid_ros_namespace_conventions'] = bool(entry.get('avoid_ros_namespace_conventions', False))
        kwargs.setdefault('history', HistoryPolicy.KEEP_LAST)
        profiles.append(QoSProfile(**kwargs))
    return profiles


def _playable(profile):
    """A copy of a recorded offer that a publisher can use: keep_last(10), and infinite
    durations as 'unspecified' (rmw's default, which is infinite) rather than a number
    that some rmw conversions overflow on."""
    def finite(duration):
        return Duration() if duration.nanoseconds >= INFINITE_NS else duration
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=PLAYBACK_DEPTH,
        reliability=profile.reliability, durability=profile.durability,
        deadline=finite(profile.deadline), lifespan=finite(profile.lifespan),
        liveliness=profile.liveliness,
        liveliness_lease_duration=finite(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def playback_qos(profiles):
    """The QoS a player offers for a topic recorded with these offers (rosbag2's rule):
    the recorded profile when all publishers agreed, otherwise the default (reliable,
    volatile, keep_last 10). Returns (profile, warning or None)."""
    if not profiles:
        return QoSProfile(depth=PLAYBACK_DEPTH), None
    playable = [_playable(p) for p in profiles]
    first = profile_to_dict(playable[0])
    if all(profile_to_dict(p) == first for p in playable[1:]):
        return playable[0], None
    return QoSProfile(depth=PLAYBACK_DEPTH), (
        f'{len(profiles)} publishers offered different QoS; playing with the default '
        '(reliable, volatile, keep_last 10)')


def overrides_from_yaml(text, source='QoS overrides'):
    """{topic: {policy: value}} of a rosbag2 QoS-override file (`--qos-profile-overrides-path`):
    a mapping of topic names to profiles in the offered_qos_profiles form, each key
    optional. QosYamlError naming the topic and key that are wrong."""
    try:
        document = yaml.safe_load(text) if text and text.strip() else {}
    except yaml.YAMLError as error:
        raise QosYamlError(f'{source}: not YAML: {error}') from None
    if not isinstance(document, dict) or not all(isinstance(v, dict) for v in document.values()):
        raise QosYamlError(f'{source}: expected a mapping of topic names to QoS profiles')
    overrides = {}
    for topic, entry in document.items():
        unknown = set(entry) - set(_KEYS)
        if unknown:
            raise QosYamlError(f'{source}: {topic}: unknown QoS key(s) {sorted(unknown)}; known: {list(_KEYS)}')
        values = {}
        for key, enum in _POLICIES:
            if key in entry:
                values[key] = _policy(enum, entry[key], f'{topic}: {key}')
        for key in _DURATIONS:
            if key in entry:
                values[key] = _duration(entry[key], f'{topic}: {key}')
        if 'depth' in entry:
            if isinstance(entry['depth'], bool) or not isinstance(entry['depth'], int) or entry['depth'] < 0:
                raise QosYamlError(f'{source}: {topic}: depth must be a non-negative integer, got {entry["depth"]!r}')
            values['depth'] = entry['depth']
        if 'avoid_ros_namespace_conventions' in entry:
            values['avoid_ros_namespace_conventions'] = bool(entry['avoid_ros_namespace_conventions'])
        overrides[str(topic)] = values
    return overrides


def with_override(profile, override):
    """A copy of `profile` with the policies of `override` (overrides_from_yaml) set."""
    values = {key: getattr(profile, key) for key in _KEYS}
    values.update(override or {})
    return QoSProfile(**values)


def request_for_offers(profiles, depth=100):
    """A subscription QoS that matches every offer (for a recorder or `topic echo`):
    reliable only if all publishers are, transient local only if all are."""
    reliable = bool(profiles) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
