# A PPE trained on long pushes, long greedy pushes, the tracker searching the whole circle
# (an extension for fewer stage-1 pushes; docs/diagnosis/stage1_long_ppe). The evaluation
# reads the perception and planner sections (--config FILE, with --weights
# ros2_ws/src/push_planner/weights_long_push_ppe); the graph reads all three
# (python -m push_bringup.launcher --config FILE, from the repository's root).
perception:
  ros__parameters:
    max_step_rotation_deg: 180.0
ppe:
  ros__parameters:
    checkpoint: ros2_ws/src/push_planner/weights_long_push_ppe/ppe.pt
planner:
  ros__parameters:
    planner.stage1_max_travel: 0.087
