"""The monitor: subscribes to all of a run's traffic, checks connectivity, writes the MCAP log."""
