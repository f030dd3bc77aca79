# The long-push PPE's configuration (../long_push_ppe/graph.yaml) with the planner near the
# table edge (push_learning.evaluation.variants.EDGE_AWARE: stage 2's aim moved in from the
# edge, stage 1's pushes short there), both extensions; chosen on the dev split
# (docs/diagnosis/stage1_long_ppe). Use with --weights ros2_ws/src/push_planner/weights_long_push_ppe.
perception:
  ros__parameters:
    max_step_rotation_deg: 180.0
ppe:
  ros__parameters:
    checkpoint: ros2_ws/src/push_planner/weights_long_push_ppe/ppe.pt
planner:
  ros__parameters:
    planner.stage1_max_travel: 0.087
    planner.stage2_edge_clearance: 0.02
    planner.stage2_edge_max_shift: 0.03
    planner.stage1_short_push_band: 0.02
