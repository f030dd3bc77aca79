planner:
  ros__parameters:
    planner.stage1_drift_gain: 1.0
