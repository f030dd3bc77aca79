"""Evaluation commands: perception accuracy, model metrics, closed-loop experiments."""
