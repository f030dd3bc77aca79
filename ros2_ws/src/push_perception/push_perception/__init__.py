"""Object masks, VCOM, contour, pose tracking and contact features from overhead images, as a library and a node."""
