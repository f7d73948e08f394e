"""The live monitor: the handler (samples in, log entries out), the audit, the process loop."""
