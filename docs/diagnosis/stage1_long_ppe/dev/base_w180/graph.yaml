perception:
  ros__parameters:
    max_step_rotation_deg: 180.0
