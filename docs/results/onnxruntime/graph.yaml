planner:
  ros__parameters:
    planner.inference_runtime: onnxruntime
