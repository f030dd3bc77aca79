"""CAP, FDE and PPE networks, their shared encoder, normalisation and checkpoints."""
