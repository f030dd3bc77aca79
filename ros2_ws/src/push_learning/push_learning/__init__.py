"""The learning side: dataset collection in the simulator, training, and the evaluation (push_planner is the runtime)."""
