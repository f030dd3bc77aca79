# What perception sees of the object in one camera image.

uint8 STATUS_OK = 0
# The image could not be used (wrong encoding or size, empty).
uint8 STATUS_BAD_IMAGE = 1
# No object in view.
uint8 STATUS_NO_OBJECT = 2
# More than one object-like region in view.
uint8 STATUS_MULTIPLE_OBJECTS = 3
# The object touches the image border: its VCOM would be wrong.
uint8 STATUS_TOUCHES_BORDER = 4
# No camera info (or camera pose) received yet: pixels cannot be mapped to the table.
uint8 STATUS_NO_CAMERA_INFO = 5

# Stamp copied from the camera image; frame `table`.
std_msgs/Header header
# Episode id from /sim/episode; the tracker restarts when it changes.
uint32 episode
# One of the STATUS_* constants; every field below is valid only when STATUS_OK.
uint8 status
# Human-readable reason for a status other than STATUS_OK.
string message
# mono8 object mask, 255 = object, same size as the camera image.
sensor_msgs/Image mask
# [m] visual centre of mass (area centroid of the mask), table frame, z = 0.
geometry_msgs/Point vcom
# [m] object contour, counter-clockwise in the table frame, z = 0.
geometry_msgs/Polygon contour
# [m^2] area of the object's top face.
float64 area
# Tracked object pose in the table frame: position = VCOM, orientation = rotation
# about z relative to the object's orientation at the start of the episode.
geometry_msgs/Pose pose
# [rad] the same rotation as `pose`, as a yaw angle (continuous, not wrapped).
float64 yaw
