planner:
  ros__parameters:
    planner.stop_margin_position: 0.01
