"""Talos: the physical world of LOGOS, a MuJoCo simulation of a pick-and-place table."""

import os

# Headless rendering only works with EGL here; dm_control reads this when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
