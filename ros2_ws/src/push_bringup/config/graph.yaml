# The graph's configuration, as a ROS 2 parameter file: the launcher
# (python -m push_bringup.launcher [--config FILE]) and the launch file
# (ros2 launch push_bringup push_graph.launch.py [config:=FILE]) both read it, and the
# evaluation commands read its planner.*, sim's world.* and perception's segmentation.*,
# plane_height and max_step_rotation_deg (--config FILE; push_learning.run_configuration).
#
# A parameter not set here keeps the default its node declares. To see every parameter
# of a running node with its value, units and reason:
#     ros2 param dump /planner          ros2 param describe /planner planner.candidate_gap
# The planner's tuned constants are parameters planner.<field> of push_planner's
# PlannerConfig (the dataclass holds each default, with its reason, once); an optional
# length (candidate_gap, stage1_max_travel) or gain (stage1_drift_gain) is switched off
# with a negative value.
# The simulated world's are parameters world.<field> of the sim (push_sim's WorldConfig:
# friction, mass, push speed, camera, settling), and the evaluation commands read them
# from here too (--config FILE).
sim:
  ros__parameters:
    publish_rate: 2.0             # [Hz] camera frames between pushes (0: only after resets and pushes)
    # For example, a table twice as slippery as the training world's:
    #   world.table_friction: 0.25
perception:
  ros__parameters: {}
    # For example, a segmentation whose thin parts break up (an extension, off by
    # default): regions within 8 px joined as one object (docs/evaluation.md):
    #   segmentation.join_gap_px: 8
    # or one known to cut 2 px into the outline, grown back by what
    # push_perception.outline_calibration measured on a known object (an extension):
    #   segmentation.outline_offset_px: 2
ppe:
  ros__parameters: {}
planner:
  ros__parameters: {}
    # For example, the paper's CAP samples as drawn and 2 cm greedy pushes aimed at the
    # target:
    #   planner.candidate_gap: -1.0
    #   planner.stage1_max_travel: -1.0
    #   planner.stage1_drift_gain: -1.0
    # Or CAP's and FDE's forward passes in ONNX Runtime (an extension; the same graphs,
    # about 1 ms less a decision on one core):
    #   planner.inference_runtime: onnxruntime
    # Or PPE's PCOM refined by FDE from the pushes so far (an extension, docs/evaluation.md):
    #   planner.refine_pcom: true
