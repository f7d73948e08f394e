"""The monitor, in three parts: `live` subscribes to a run's traffic, audits every step and checks
connectivity; `log` records what it finds (MCAP, and a live view); `analysis` reads a log back."""
