planner:
  ros__parameters:
    planner.stage1_edge_margin: 0.01
