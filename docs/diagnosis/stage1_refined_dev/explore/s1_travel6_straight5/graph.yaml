planner:
  ros__parameters:
    planner.refine_pcom: true
    planner.stage1_max_travel: 0.06
    planner.stage1_straight_turn_deg: 5.0
