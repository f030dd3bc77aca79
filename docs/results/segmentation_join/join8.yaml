perception:
  ros__parameters:
    segmentation.join_gap_px: 8
