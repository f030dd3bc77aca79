planner:
  ros__parameters:
    planner.stage1_max_travel: 0.087
