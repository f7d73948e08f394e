"""The log: its records, their channels (schema and codec side by side) and the recorder."""
