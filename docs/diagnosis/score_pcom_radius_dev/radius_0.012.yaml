planner:
  ros__parameters:
    planner.score_pcom_radius: 0.012
