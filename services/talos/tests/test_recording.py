"""Rerun recordings of executed and imagined worlds are written and verify with the rerun CLI."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import msgspec
import pytest

from logos_shared.world import CameraSpec
from logos_talos.scenarios import default_scene
from logos_talos.recording import Recorder
from logos_talos.scenarios import pick_and_place, wall_scene
from logos_talos.world import World


def rerun_cli() -> str:
    exe = Path(sys.executable).with_name("rerun")
    found = str(exe) if exe.exists() else shutil.which("rerun")
    if found is None:
        pytest.fail("the rerun executable (from rerun-sdk) is not installed next to this Python")
    return found


def run_cli(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    # A private config dir, with usage analytics off, so the test leaves the user's settings alone.
    env = dict(os.environ, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "config"))
    subprocess.run([rerun_cli(), "analytics", "disable"], env=env, capture_output=True, timeout=60)
    return subprocess.run([rerun_cli(), *args], env=env, capture_output=True, text=True, timeout=120)


def test_recording_of_execution_and_rollouts_verifies(tmp_path):
    path = tmp_path / "goal.rrd"
    recorder = Recorder(path, recording_id="test-goal", strict=True)
    world = World(wall_scene())
    failed = world.simulate(pick_and_place(), recorder=recorder, rollout_id="direct")
    assert not failed.success
    ok = world.simulate(pick_and_place(via_waypoint=True), recorder=recorder, rollout_id="waypoint")
    assert ok.success
    for step in pick_and_place(via_waypoint=True):
        assert world.execute(step, recorder=recorder).success
    world.apply_push("green_block", displacement=(0.0, -0.05), recorder=recorder)
    recorder.close()
    assert path.stat().st_size > 10_000

    verify = run_cli(tmp_path, "rrd", "verify", str(path))
    assert verify.returncode == 0, verify.stderr
    printed = run_cli(tmp_path, "rrd", "print", str(path))
    assert printed.returncode == 0, printed.stderr
    for entity in (
        "/world/bodies/red_block",
        "/world/bodies/gripper_left_finger",
        "/world/bodies/target_bin",
        "/world/bodies/wall",
        "/world/log",
        "/imagined/direct/bodies/red_block",
        "/imagined/direct/log",
        "/imagined/waypoint/bodies/gripper",
    ):
        assert entity in printed.stdout, entity


def test_recordings_are_made_in_strict_mode(tmp_path):
    import rerun as rr

    assert rr.strict_mode()
    with pytest.raises(ValueError):
        rr.Boxes3D(half_sizes=[[0.1, 0.2]])  # two components where three are needed


def test_camera_image_is_rendered_and_logged(tmp_path):
    scene = msgspec.structs.replace(default_scene(), camera=CameraSpec(width=160, height=120))
    world = World(scene)
    image = world.render()  # headless through EGL (scripts/test sets MUJOCO_GL=egl)
    assert image.shape == (120, 160, 3) and image.std() > 5
    world.apply_push("red_block", displacement=(0.0, 0.15))
    moved = world.render()
    assert (moved != image).any(), "the camera image does not follow the physics"
    recorder = Recorder(tmp_path / "cam.rrd", strict=True)
    recorder.log_image("world/camera", image, world.time)
    recorder.close()
    assert run_cli(tmp_path, "rrd", "verify", str(tmp_path / "cam.rrd")).returncode == 0
