perception:
  ros__parameters:
    max_step_rotation_deg: 180.0
planner:
  ros__parameters:
    planner.stage1_max_travel: 0.087
