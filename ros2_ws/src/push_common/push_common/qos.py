"""The graph's QoS profiles, one per kind of topic (docs/contracts.md: state is latched,
events are not). Every node and client of the project takes its profiles from here."""
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: One current value a late joiner needs at once: the camera model, the episode.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: State with a short history a late joiner catches up on: observations, /pcom, ground truth.
STATE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Camera images: reliable, so the post-push frame every consumer waits for is never
#: dropped (a reliable publisher also serves best-effort, sensor-data subscribers).
STREAM = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)

#: Events, each once and in order: executed pushes, contact features, markers.
EVENTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

#: [s] A service or action reply this late is taken as lost. rmw_fastrtps serves a request
#: that arrives before the server has matched the client's reply reader, waits 100 ms for
#: that match and then drops the reply ("client will not receive response"): right after
#: discovery on a busy machine. The request was served; the clients recover
#: (push_bringup.commander, push_planner.graph_environment).
REPLY_LOST_AFTER = 2.0
