planner:
  ros__parameters:
    planner.stage1_switch_distance: 0.06
