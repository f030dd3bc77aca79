"""The physical set-up every package shares (paper, section V): a square table, a
cylindrical pusher, objects of one thickness. Each value is typed here once: the
simulator builds this world, perception measures in it, the planner plans within it,
and a robot driver must match it (docs/contracts.md)."""

#: m: the table spans x, y in [-0.3, 0.3], a 60 cm square centred at the table frame's origin.
TABLE_HALF_SIZE = 0.3

#: m: radius of the pusher's disc (paper: 0.5 cm).
PUSHER_RADIUS = 0.005

#: m: thickness of the objects; their top face, at this height, is the plane that
#: perception maps image pixels to.
OBJECT_THICKNESS = 0.02

#: m: the longest push the executor accepts (ExecutePush refuses longer ones).
MAX_PUSH_LENGTH = 0.1

#: m: a push may start and end this far past the table edge, so that an object that
#: overhangs the edge can still be turned back.
PUSHER_REACH_BEYOND_TABLE = 0.03