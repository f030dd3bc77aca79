planner:
  ros__parameters:
    planner.push_length: 0.035
