planner:
  ros__parameters:
    planner.refine_pcom: true
    planner.stage1_switch_distance: 0.08
