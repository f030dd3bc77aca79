# A straight planar push of the pusher tip, in the `table` frame.
# The pusher (a vertical cylinder, radius 0.005 m) is lowered at `start`, moved in a
# straight line to `end` at a constant height, then lifted clear.

# [m] pusher centre where the push begins, table frame; z is ignored (set 0).
geometry_msgs/Point start
# [m] pusher centre where the push ends, table frame; z is ignored (set 0).
geometry_msgs/Point end
# [m/s] pusher speed along the line, in [0.001, 0.5]; 0 means the executor's default
# (quasi-static); NaN and negative values are refused.
float64 speed
