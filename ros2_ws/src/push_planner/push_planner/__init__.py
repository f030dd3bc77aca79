"""CAP, FDE and PPE models, their training and evaluation, the 2-stage planner library, and the PPE and planner nodes."""
