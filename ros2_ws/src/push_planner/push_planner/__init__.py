"""The runtime: CAP, FDE and PPE models at inference, the 2-stage planner library, and the PPE and planner nodes.

Collection, training and evaluation live in push_learning; nothing here imports them or the simulator."""
