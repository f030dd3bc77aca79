planner:
  ros__parameters:
    planner.stop_margin_orientation: 0.05235987755982989
