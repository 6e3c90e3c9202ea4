"""The LOGOS web dashboard: a process of its own that shows the agent live in a browser."""
