planner:
  ros__parameters:
    planner.stage1_drift_gain: 0.5
