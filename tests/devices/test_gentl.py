"""harvesters GenTL camera against real GenTL producers: Viky (genicam 1.6.0, free run) and
TLSimu (genicam 1.5.0, TriggerMode/TriggerSoftware), see gentl_producers.py."""
import os

import numpy as np
import pytest

from slgui.devices.camera import TriggerMode
from slgui.devices.capabilities import CameraCaps
from slgui.devices.errors import DeviceNotFound, DeviceStateError, DeviceTimeout
from slgui.devices.gentl_camera import GenTLCamera, list_gentl_devices, producer_paths


def test_discovery_lists_both_producers(viky_cti, tlsimu_cti):
    devs = list_gentl_devices([viky_cti, tlsimu_cti])
    serials = {d["serial_number"] for d in devs}
    assert {"0", "1", "2", "SN_InterfaceA_0", "SN_InterfaceB_1"} <= serials
    assert {d["model"] for d in devs} >= {"Viky", "TLSimuMono"}


def test_producers_from_genicam_gentl64_path(monkeypatch, viky_cti, tmp_path):
    monkeypatch.setenv("GENICAM_GENTL64_PATH", os.pathsep.join([str(tmp_path), os.path.dirname(viky_cti)]))
    assert viky_cti in producer_paths()
    monkeypatch.setenv("GENICAM_GENTL64_PATH", str(tmp_path))
    with pytest.raises(ValueError, match="GENICAM_GENTL64_PATH"):
        producer_paths()
    with pytest.raises(ValueError, match="producer not found"):
        producer_paths([str(tmp_path / "nope.cti")])


def test_open_by_serial_reports_info_and_capabilities(viky_cti):
    with GenTLCamera([viky_cti], serial="2") as cam:
        info = cam.info()
        assert info.model == "Viky" and info.serial == "2" and info.extra["id"] == "VikyTL_DEV_blue"
        assert cam.capabilities() & CameraCaps.FREE_RUN
        assert CameraCaps.SOFTWARE_TRIGGER not in cam.capabilities()   # Viky has no trigger nodes
        assert cam.pixel_format == "Mono8"                 # switched from RGBa8
        with pytest.raises(ValueError, match="does not support software"):
            cam.set_trigger_mode("software")


def test_unknown_serial_names_the_available_devices(viky_cti):
    with pytest.raises(DeviceNotFound, match="no GenTL device with serial '99'.*VikyTL_DEV_red/0"):
        GenTLCamera([viky_cti], serial="99").open()


def test_free_run_grab_copies_frames(viky_cti):
    with GenTLCamera([viky_cti], serial="0", frame_rate_hz=200) as cam:
        assert cam.sensor_shape == (400, 400)
        with pytest.raises(DeviceStateError, match="before start"):
            cam.grab(1.0)
        cam.start()
        a = cam.grab(2.0)
        b = cam.grab(2.0)
        assert a.image.shape == (400, 400) and a.image.dtype == np.uint8
        assert a.image.flags.owndata or a.image.base is None or a.image.base.flags.owndata
        assert b.frame_id == a.frame_id + 1
        assert b.meta["device_frame_id"] > a.meta["device_frame_id"]
        with pytest.raises(DeviceStateError, match="stop acquisition"):
            cam.set_trigger_mode("free_run")


def test_software_trigger_on_tlsimu(tlsimu_cti):
    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceA_0") as cam:
        caps = cam.capabilities()
        assert CameraCaps.SOFTWARE_TRIGGER in caps and CameraCaps.FREE_RUN in caps
        cam.set_trigger_mode(TriggerMode.SOFTWARE)
        assert cam._node("TriggerMode").value == "On"
        assert cam._node("TriggerSource").value == "Software"
        cam.start()
        frames = []
        for _ in range(3):
            cam.trigger()
            frames.append(cam.grab(2.0))
        # TLSimu fills row 0 with a ramp that advances by one per frame
        first = [int(f.image[0, 0]) for f in frames]
        assert first[1] - first[0] == 1 and first[2] - first[1] == 1
        assert [f.meta["device_frame_id"] for f in frames] == sorted(f.meta["device_frame_id"] for f in frames)


def test_grab_timeout_when_no_trigger_comes(tlsimu_cti):
    import time

    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceA_0") as cam:
        cam.set_trigger_mode("software")
        cam.start()
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout, match="no frame within 0.2 s \\(software trigger"):
            cam.grab(0.2)
        assert time.monotonic() - t0 < 1.5
        with pytest.raises(ValueError, match="positive"):
            cam.grab(0)


def test_stale_frames_are_drained_before_a_triggered_frame(tlsimu_cti):
    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceB_0") as cam:
        cam.start()                       # free run fills the buffers
        import time
        time.sleep(0.1)
        assert cam.flush() >= 1
        cam.stop()
        cam.set_trigger_mode("software")
        cam.start()
        cam.trigger()
        f = cam.grab(2.0)
        with pytest.raises(DeviceTimeout):
            cam.grab(0.1)                 # exactly one frame per trigger
        assert f.trigger_mode is TriggerMode.SOFTWARE


def test_1000_frames_without_buffer_exhaustion(tlsimu_cti):
    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceA_0", num_buffers=4) as cam:
        assert cam._ia.num_buffers == max(4, cam._ia.min_num_buffers)   # small pool: reuse
        cam.start()
        ids = [cam.grab(2.0).frame_id for _ in range(1000)]
        assert ids == list(range(ids[0], ids[0] + 1000))
        assert cam.incomplete == 0


def test_trigger_selector_is_set_before_mode_and_source():
    cam = GenTLCamera.__new__(GenTLCamera)
    writes = []

    class Node:
        def __init__(self, name, symbols=()):
            self.name, self.symbolics = name, symbols

        def get_access_mode(self):
            return 4

        @property
        def value(self):
            return None

        @value.setter
        def value(self, v):
            writes.append((self.name, v))

    class NM:
        nodes = {"TriggerSelector": Node("TriggerSelector", ("AcquisitionStart", "FrameStart")),
                 "TriggerMode": Node("TriggerMode", ("Off", "On")),
                 "TriggerSource": Node("TriggerSource", ("Software", "Line0")),
                 "TriggerActivation": Node("TriggerActivation", ("RisingEdge",))}

        def has_node(self, n):
            return n in self.nodes

        def get_node(self, n):
            return self.nodes[n]

    cam._nm = NM()
    cam.name = "stub"
    cam.hardware_line = "Line0"
    cam._apply_trigger(TriggerMode.HARDWARE)
    assert writes == [("TriggerSelector", "FrameStart"), ("TriggerMode", "On"),
                      ("TriggerSource", "Line0"), ("TriggerActivation", "RisingEdge")]
    writes.clear()
    cam._apply_trigger(TriggerMode.FREE_RUN)
    assert writes == [("TriggerSelector", "FrameStart"), ("TriggerMode", "Off")]


def test_incomplete_buffers_are_skipped_until_a_complete_one(tlsimu_cti):
    """harvesters requeues incomplete buffers and returns None from try_fetch (firing the
    INCOMPLETE_BUFFER callback); the driver keeps waiting within its own deadline."""
    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceA_0") as cam:
        cam.start()
        real = cam._ia.try_fetch
        calls = {"n": 0}

        def flaky(timeout):
            calls["n"] += 1
            if calls["n"] <= 3:
                cam.incomplete += 1           # what the INCOMPLETE_BUFFER callback does
                return None
            return real(timeout=timeout)

        cam._ia.try_fetch = flaky
        f = cam.grab(2.0)
        assert f.image.shape == cam.sensor_shape and cam.incomplete == 3


def test_pixel_format_is_set_and_frames_decode_what_the_buffer_holds(tlsimu_cti):
    with GenTLCamera([tlsimu_cti], serial="SN_InterfaceA_0") as cam:
        assert {"Mono8", "Mono16"} <= set(cam.pixel_formats())
        cam.set_pixel_format("Mono16")
        assert cam._node("PixelFormat").value == "Mono16" and cam.bit_depth == 16
        f = cam.snap(2.0)
        # TLSimu keeps streaming Mono8 whatever the node says: decode by the buffer's format
        assert f.meta["pixel_format"] == "Mono8" and f.image.dtype == np.uint8 and f.bit_depth == 8
        with pytest.raises(ValueError, match="not offered"):
            cam.set_pixel_format("Mono42")
        cam.start()
        with pytest.raises(DeviceStateError, match="stop acquisition"):
            cam.set_pixel_format("Mono8")


def test_roi_writes_offsets_and_size_in_a_safe_order():
    from slgui.devices.camera import Roi

    cam = GenTLCamera.__new__(GenTLCamera)
    writes, values = [], {"Width": 512, "Height": 512, "OffsetX": 0, "OffsetY": 0}

    class Node:
        def __init__(self, name):
            self.name = name

        def get_access_mode(self):
            return 4

        @property
        def value(self):
            return values[self.name]

        @value.setter
        def value(self, v):
            writes.append((self.name, v))
            values[self.name] = v

    class NM:
        def has_node(self, n):
            return n in values

        def get_node(self, n):
            return Node(n)

    cam._nm, cam.name = NM(), "stub"
    cam._do_set_roi(Roi(32, 16, 128, 64))
    assert writes == [("OffsetX", 0), ("OffsetY", 0), ("Width", 128), ("Height", 64),
                      ("OffsetX", 32), ("OffsetY", 16)]
    assert cam._shape == (64, 128)
