"""The real firmware sketch, compiled for the host with g++, speaks the same protocol as
the emulator (so the two cannot drift apart) and drives the slgui driver."""
import os
import shutil
import subprocess
import time
import tty
from pathlib import Path

import pytest

from slgui.devices.serial_trigger import SerialTrigger
from slgui.devices.trigger import TriggerState
from slgui.io.resources import resource_path

from .trigger_protocol_cases import run_cases


@pytest.fixture(scope="module")
def firmware_binary(tmp_path_factory):
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.fail("a C++ compiler (g++) is needed to build the trigger firmware for the host")
    src = resource_path("firmware", "slgui_trigger")
    out = tmp_path_factory.mktemp("fw") / "slgui_trigger_host"
    r = subprocess.run([cxx, "-O1", "-Wall", "-Wextra", "-Werror", f"-I{src / 'host'}",
                        "-x", "c++", str(src / "slgui_trigger.ino"), "-x", "none",
                        str(src / "host" / "host_main.cpp"), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture
def firmware_port(firmware_binary, tmp_path):
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    edges = tmp_path / "edges.txt"
    proc = subprocess.Popen([str(firmware_binary)], stdin=master, stdout=master,
                            env={**os.environ, "SLGUI_TRIG_EDGES": str(edges)})
    os.close(master)
    try:
        yield os.ttyname(slave), edges
    finally:
        proc.terminate()
        proc.wait(timeout=5)
        os.close(slave)


def test_sketch_compiles_warning_free(firmware_binary):
    assert Path(firmware_binary).is_file()


def test_host_firmware_protocol_round_trips(firmware_port):
    port, _ = firmware_port
    assert run_cases(port) == []


def test_driver_runs_a_train_on_the_host_firmware(firmware_port):
    port, edges = firmware_port
    with SerialTrigger(port, timeout_s=1.0) as trig:
        assert trig.info().model == "chipKIT-Max32"
        trig.configure(10, 2000, 25)
        trig.start()
        st = trig.wait_done(10.0)
        assert st.state == TriggerState.DONE and st.sent == 25
    lines = [tuple(int(x) for x in ln.split()) for ln in edges.read_text().split("\n") if ln]
    cam_rises = [t for t, pin, lvl in lines if pin == 3 and lvl == 1]
    proj_rises = [t for t, pin, lvl in lines if pin == 5 and lvl == 1]
    assert len(cam_rises) == 25 and len(proj_rises) == 25
    # paced by the 2000 us period (a late edge is not caught up by a burst)
    assert (cam_rises[-1] - cam_rises[0]) / 24 >= 2000 * 0.75
    falls = [t for t, pin, lvl in lines if pin == 3 and lvl == 0]
    assert all(f > r for r, f in zip(cam_rises, falls))
