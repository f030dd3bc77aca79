# Stage 2's aim moved in from the edge alone (docs/diagnosis/edge_aim_dev/README.md).
planner:
  ros__parameters:
    planner.stage2_edge_clearance: 0.02
    planner.stage2_edge_max_shift: 0.03
