# The object's mask and visual centre in one camera image, as soon as perception has
# them: published before the tracker's pose and the full /perception/observation of the
# same image follow, only for an image whose observation is good (STATUS_OK). The PPE
# needs no pose, so it steps on this one while the tracker works.

# Stamp copied from the camera image; frame `table`.
std_msgs/Header header
# Episode id from /push/episode, as in the observation of the same image.
uint32 episode
# mono8 object mask, 255 = object, same size as the camera image.
sensor_msgs/Image mask
# [m] visual centre of mass (area centroid of the mask), table frame, z = 0.
geometry_msgs/Point vcom
