planner:
  ros__parameters:
    planner.stage1_face_turn_deg: 30.0
