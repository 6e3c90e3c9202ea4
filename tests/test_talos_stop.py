"""An armed ``stop`` disturbance takes talos down right after the step it names (the service-down
scenario), whatever the timing. Its own module: the talos it starts must be the only one on the bus."""

from __future__ import annotations

import pytest
from conftest import ServiceProcess, _wait_present

from logos_shared.bus import Bus
from logos_shared.errors import Unavailable
from logos_shared.messages import talos
from logos_talos.scenarios import pick_and_place

CALL = 60.0


def test_an_armed_stop_takes_talos_down_right_after_the_step(config, router, tmp_path):
    proc = ServiceProcess(["-m", "logos_talos.node"], tmp_path / "talos.log")
    try:
        _wait_present(config, talos.SERVICE, proc)
        with Bus(config.bus) as bus:
            after = talos.AfterStep(schema=pick_and_place()[0].schema)
            assert bus.call(talos.DISTURB, talos.Disturb(after=after, stop=True), timeout=CALL).armed
            first = bus.call(talos.EXECUTE, talos.Execute(step=pick_and_place()[0]), timeout=CALL).outcome
            assert first.success and first.observed.holds("arm_at(gripper, red_block)")
            with pytest.raises(Unavailable):
                bus.call(talos.EXECUTE, talos.Execute(step=pick_and_place()[1]), timeout=CALL)
            assert proc.proc.wait(30) == 0, proc.log.read_text()
    finally:
        proc.stop()
