planner:
  ros__parameters:
    planner.push_length: 0.035
    planner.subgoal_translation: 0.035
