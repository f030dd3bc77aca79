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
#: (push_bringup.commander; push_planner.listing_action_client by ACCEPT_REPLY_GRACE).
REPLY_LOST_AFTER = 2.0

#: [s] The /execute_push server sends a push's accept reply before the status array that
#: lists the push; a reply still missing this long after the listing is taken as lost
#: (push_planner.listing_action_client), and the push as accepted.
ACCEPT_REPLY_GRACE = 0.25

#: [s] How long the sim keeps a push's result for a client to ask for it. The planner asks
#: at once, or ACCEPT_REPLY_GRACE after the listing when the accept reply was lost. Every
#: status array lists each goal whose result is kept, and the server publishes one on each
#: of a push's three state changes: at 3 s the planner decoded ~70 goals each time, its
#: largest overhead per push (docs/results/experiments/status_array_cost.md).
EXECUTE_PUSH_RESULT_KEPT = 1.0
