# State of the current pushing episode, published by the simulator (or robot driver)
# on /sim/episode with transient-local durability, after every reset and when it ends.

# Stamp of the reset (sim time); frame `table`.
std_msgs/Header header
# Increments on every reset; consumers restart their per-episode state when it changes.
uint32 id
# Name of the spawned shape ("" for a user polygon).
string shape
# False once the episode has ended (for example the object fell off the table).
bool active
# Why the episode ended, or "" while active.
string message
