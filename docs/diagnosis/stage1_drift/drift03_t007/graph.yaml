planner:
  ros__parameters:
    planner.stage1_drift_gain: 0.3
    planner.stage1_max_travel: 0.07
