perception:
  ros__parameters:
    max_step_rotation_deg: 180.0
planner:
  ros__parameters:
    planner.stage1_max_travel: 0.087
    planner.stage2_edge_clearance: 0.02
    planner.stage2_edge_max_shift: 0.03
    planner.stage1_short_push_band: 0.02
