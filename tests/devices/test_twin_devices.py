"""Twin devices render through the digital twin and keep real-device semantics."""
import numpy as np
import pytest

from slgui.devices.camera import TriggerMode
from slgui.devices.errors import DeviceDisconnected, DeviceTimeout
from slgui.devices.trigger import TriggerState
from slgui.devices.twin import TwinCamera, TwinProjector, TwinTrigger

from .conftest import SMALL_PROJECTOR, patterns


@pytest.fixture
def rig3(bench):
    cam, pj, trig = TwinCamera(bench), TwinProjector(bench), TwinTrigger(bench)
    with cam, pj, trig:
        yield bench, cam, pj, trig


def test_hardware_pulses_expose_frames_of_the_sequenced_patterns(rig3):
    bench, cam, pj, trig = rig3
    w, h = SMALL_PROJECTOR
    imgs = patterns(4, (h, w), seed=9)
    pj.preload(imgs)
    cam.set_trigger_mode(TriggerMode.HARDWARE)
    cam.start()
    pj.start_sequence([3, 1, 2, 0])
    trig.configure(10, 9800, 4)
    trig.start()
    frames = [cam.grab(5.0) for _ in range(4)]
    assert trig.wait_done(5.0).state == TriggerState.DONE
    assert [f.meta["projector_label"] for f in frames] == [3, 1, 2, 0]
    assert [f.trigger_mode for f in frames] == [TriggerMode.HARDWARE] * 4
    with pytest.raises(DeviceTimeout):
        cam.grab(0.1)


def test_frames_match_the_twin_capture(rig3, small_twin, plane_scene):
    bench, cam, pj, _ = rig3
    w, h = SMALL_PROJECTOR
    img = patterns(1, (h, w), seed=2)[0]
    pj.show(img)
    cam.set_trigger_mode("software")
    cam.start()
    cam.trigger()
    f = cam.grab(5.0)
    ref = small_twin.optical(small_twin.view(plane_scene), img)
    assert np.corrcoef(f.image.ravel().astype(float), ref.ravel())[0, 1] > 0.95


def test_exposure_illumination_and_power_scale_the_signal(rig3):
    bench, cam, pj, _ = rig3
    w, h = SMALL_PROJECTOR
    pj.show(np.full((h, w), 255, np.uint8))
    cam.set_trigger_mode("software")
    cam.start()

    def level():
        cam.trigger()
        return float(cam.grab(5.0).image.mean())

    cam.set_exposure(2400)
    base = level()
    cam.set_exposure(1200)
    assert level() == pytest.approx(base / 2, rel=0.1)
    cam.set_exposure(2400)
    pj.set_illumination(1200, 2400)            # light for half the exposure
    assert level() == pytest.approx(base / 2, rel=0.1)
    pj.set_illumination(2400, 2400)
    pj.set_power(0.25)
    assert level() == pytest.approx(base / 4, rel=0.15)


def test_stalled_and_vanished_camera(rig3):
    _, cam, _, _ = rig3
    cam.set_trigger_mode("software")
    cam.start()
    cam.stall_after(1)
    cam.trigger()
    cam.grab(5.0)
    cam.trigger()
    with pytest.raises(DeviceTimeout, match="no frame within 0.1 s"):
        cam.grab(0.1)
    cam.vanish()
    with pytest.raises(DeviceDisconnected, match="vanished"):
        cam.trigger()


def test_buffer_overflow_drops_the_oldest(bench):
    cam = TwinCamera(bench, num_buffers=2)
    with cam:
        cam.set_trigger_mode("software")
        cam.start()
        for _ in range(3):
            cam.trigger()
        assert cam.dropped == 1
        assert cam.grab(1.0).frame_id == 2


def test_free_run_is_paced(bench):
    import time

    cam = TwinCamera(bench, frame_period_s=0.05)
    with cam:
        cam.start()
        t0 = time.monotonic()
        fs = [cam.grab(5.0) for _ in range(4)]
        cam.stop()
    assert fs[-1].timestamp_s - fs[0].timestamp_s >= 3 * 0.05 * 0.9
    assert time.monotonic() - t0 < 10
