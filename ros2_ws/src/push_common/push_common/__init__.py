"""What every package of the project shares: the physical set-up (`workspace`), configuration
dataclasses as ROS parameters and parameter files (`dataclass_parameters`), how a node
process runs and stops (`node_main`)."""
