planner:
  ros__parameters:
    planner.candidate_gap: 0.0035
