planner:
  ros__parameters:
    planner.stop_margin_orientation: 0.013089969389957471
