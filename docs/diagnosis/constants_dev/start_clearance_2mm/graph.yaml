planner:
  ros__parameters:
    planner.start_clearance: 0.002
