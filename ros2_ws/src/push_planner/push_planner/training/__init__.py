"""Trainers for CAP, FDE and PPE (CLI: python -m push_planner.training.train_cap ...)."""
