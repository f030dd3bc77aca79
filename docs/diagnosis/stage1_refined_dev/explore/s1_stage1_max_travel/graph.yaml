planner:
  ros__parameters:
    planner.refine_pcom: true
    planner.stage1_max_travel: 0.06
