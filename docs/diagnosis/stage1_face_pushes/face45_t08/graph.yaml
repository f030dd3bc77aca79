planner:
  ros__parameters:
    planner.stage1_face_turn_deg: 45.0
    planner.stage1_max_travel: 0.08
