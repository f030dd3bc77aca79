# Geometric contact features of one push against the object contour, computed from
# the perceived polygon (Shapely-style geometry, as in the paper), not from the simulator.

# Stamp of the image the contour came from (the image before the push); frame `table`.
std_msgs/Header header
# The push these features describe.
Push push
# True if the swept pusher disc touches the object within the push length.
bool in_contact
# [m] first contact point on the object contour, table frame (z = 0); undefined if not in_contact.
geometry_msgs/Point contact_point
# Unit outward surface normal of the contour at the contact point, table frame (z = 0).
geometry_msgs/Vector3 normal
# [m] pusher travel from `push.start` until first contact; the push length if not in_contact.
float64 travel_before_contact
