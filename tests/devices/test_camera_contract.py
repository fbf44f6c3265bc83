"""Camera contract: the twin camera and the GenTL driver on real producers behave alike."""
import pytest

from slgui.devices.camera import Camera, TriggerMode
from slgui.devices.capabilities import CameraCaps
from slgui.devices.errors import DeviceStateError, DeviceTimeout
from slgui.devices.gentl_camera import GenTLCamera
from slgui.devices.twin import TwinCamera


@pytest.fixture(params=["twin", "gentl-viky", "gentl-tlsimu"])
def camera(request, bench):
    if request.param == "twin":
        cam = TwinCamera(bench, exposure_us=4800.0)
    elif request.param == "gentl-viky":
        cam = GenTLCamera([request.getfixturevalue("viky_cti")], serial="0", frame_rate_hz=200)
    else:
        cam = GenTLCamera([request.getfixturevalue("tlsimu_cti")], serial="SN_InterfaceA_0")
    with cam:
        yield cam
    assert not cam.is_open


def test_is_a_camera_with_consistent_description(camera):
    assert isinstance(camera, Camera)
    info = camera.info()
    assert info.role == "camera" and info.driver in ("twin", "gentl")
    h, w = camera.sensor_shape
    assert h > 0 and w > 0 and camera.bit_depth in (8, 10, 12, 16)
    assert CameraCaps.FREE_RUN in camera.capabilities()


def test_grab_requires_start_and_a_positive_timeout(camera):
    with pytest.raises(DeviceStateError):
        camera.grab(1.0)
    camera.start()
    with pytest.raises(ValueError):
        camera.grab(-1)
    camera.stop()


def test_free_run_frames_have_metadata(camera):
    camera.set_trigger_mode("free_run")
    camera.start()
    a, b = camera.grab(3.0), camera.grab(3.0)
    camera.stop()
    assert a.image.shape == camera.sensor_shape
    assert b.frame_id > a.frame_id and b.timestamp_s >= a.timestamp_s
    assert a.trigger_mode is TriggerMode.FREE_RUN


def test_software_trigger_where_supported(camera):
    if CameraCaps.SOFTWARE_TRIGGER not in camera.capabilities():
        with pytest.raises(ValueError, match="does not support software"):
            camera.set_trigger_mode("software")
        return
    camera.set_trigger_mode("software")
    with pytest.raises(DeviceStateError, match="before start"):
        camera.trigger()
    camera.start()
    with pytest.raises(DeviceTimeout):
        camera.grab(0.15)                        # nothing without a trigger
    camera.trigger()
    f = camera.grab(3.0)
    assert f.trigger_mode is TriggerMode.SOFTWARE and f.image.shape == camera.sensor_shape
    with pytest.raises(DeviceStateError, match="stop acquisition"):
        camera.set_trigger_mode("free_run")


def test_snap_convenience(camera):
    f = camera.snap(3.0)
    assert f.image.shape == camera.sensor_shape and not camera.is_acquiring


def test_exposure_where_settable(camera):
    if CameraCaps.EXPOSURE not in camera.capabilities():
        with pytest.raises(ValueError):
            camera.set_exposure(1000)
        return
    lo, hi = camera.exposure_range_us()
    assert camera.set_exposure(min(max(2000.0, lo), hi)) == pytest.approx(min(max(2000.0, lo), hi))
    with pytest.raises(ValueError, match="outside"):
        camera.set_exposure(hi * 10)


def test_bad_trigger_mode_name(camera):
    with pytest.raises(ValueError, match="unknown trigger mode"):
        camera.set_trigger_mode("sometimes")


def test_pixel_format_and_roi_follow_the_capabilities(camera):
    assert camera.pixel_format in camera.pixel_formats()
    camera.set_pixel_format(camera.pixel_format)          # the current one is always fine
    from slgui.devices.camera import Roi
    if CameraCaps.ROI not in camera.capabilities():
        with pytest.raises(ValueError, match="no settable ROI"):
            camera.set_roi(Roi(0, 0, 8, 8))
