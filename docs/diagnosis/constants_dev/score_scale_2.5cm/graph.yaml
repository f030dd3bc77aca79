planner:
  ros__parameters:
    planner.score_translation_scale: 0.025
