"""Trainers for CAP, FDE and PPE (CLI: python -m push_learning.training.train_cap ...)."""
