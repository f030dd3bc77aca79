planner:
  ros__parameters:
    planner.push_length: 0.045
    planner.subgoal_translation: 0.045
