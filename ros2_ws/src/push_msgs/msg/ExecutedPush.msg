# A push the executor (simulator or robot driver) has carried out, published on
# /push/executed once the object has come to rest.

# Stamp of the settled state: the post-push camera image carries the same stamp; frame `table`.
std_msgs/Header header
# Stamp of the last image before the push (the state the push was planned on).
builtin_interfaces/Time before_stamp
# Episode id (see Episode.msg) the push belongs to.
uint32 episode
# The push as executed, table frame.
Push push
# True if the pusher touched the object.
bool touched
# True if the object left the table; the episode is over.
bool fell_off
