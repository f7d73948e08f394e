"""The agent process: claims robots and steers each one from its own reading alone
(`controller`, the handler; `node`, the process loop)."""
