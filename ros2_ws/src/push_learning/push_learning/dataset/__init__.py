"""Dataset format (sharded .npz) and the per-push samples the models learn from."""
