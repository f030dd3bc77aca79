"""What every node process of the project shares: how it runs and stops (`node_main`)."""
