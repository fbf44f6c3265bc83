"""Projector contract: twin projector, DLPC350 driver on its HID fake, HDMI presenter
projector with a threaded presenter (the Qt window itself is tested in test_projector_window)."""
import threading

import numpy as np
import pytest

from slgui.devices.capabilities import ProjectorCaps
from slgui.devices.dlpc350 import DLPC350Projector
from slgui.devices.dlpc350.packing import pack_patterns
from slgui.devices.emulators.dlpc350_fake import FakeDLPC350
from slgui.devices.errors import DeviceError, DeviceStateError, DeviceTimeout
from slgui.devices.presenter import PresenterProjector
from slgui.devices.projector import Projector
from slgui.devices.twin import TwinProjector

from .conftest import SMALL_PROJECTOR, patterns


class ThreadPresenter:
    """Stands in for the GUI window: presents on another thread, then confirms."""

    def __init__(self, projector):
        self.projector = projector
        self.shown = []

    def __call__(self, req):
        def work():
            self.shown.append(req.image)
            self.projector.confirm(req.seq)
        threading.Thread(target=work, daemon=True).start()


@pytest.fixture(params=["twin", "dlpc350", "hdmi"])
def projector(request, bench):
    w, h = SMALL_PROJECTOR
    imgs = patterns(6, (h, w), seed=3)
    if request.param == "twin":
        pj = TwinProjector(bench)
        probe = lambda: bench.projected
        pulse = lambda: bench.pulse("proj", 0)
    elif request.param == "dlpc350":
        rgb, _ = pack_patterns(imgs, 8)
        fake = FakeDLPC350(rgb)
        pj = DLPC350Projector(fake, resolution=(w, h), flash_images=rgb)
        probe = fake.current_pattern
        pulse = fake.trigger_in
    else:
        pj = PresenterProjector((w, h))
        pres = ThreadPresenter(pj)
        pj.attach_presenter(pres)
        probe = lambda: pres.shown[-1] if pres.shown else None
        pulse = None
    with pj:
        yield pj, imgs, probe, pulse


def test_contract_description(projector):
    pj, _, _, _ = projector
    assert isinstance(pj, Projector) and pj.role == "projector"
    assert pj.resolution == SMALL_PROJECTOR
    assert ProjectorCaps.SHOW_IMAGE in pj.capabilities()


def test_show_presents_the_image_and_blank_darkens(projector):
    pj, imgs, probe, _ = projector
    pj.show(imgs[2])
    assert np.array_equal(probe(), imgs[2]) and not pj.is_blank
    pj.blank()
    assert pj.is_blank
    assert probe() is None or not np.asarray(probe()).any()


def test_wrong_images_are_value_errors(projector):
    pj, _, _, _ = projector
    with pytest.raises(ValueError, match="does not match"):
        pj.show(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="unsigned"):
        pj.show(np.zeros((SMALL_PROJECTOR[1], SMALL_PROJECTOR[0]), np.float32))


def test_preloaded_sequences_advance_one_pattern_per_pulse(projector):
    pj, imgs, probe, pulse = projector
    pj.preload(imgs)
    if ProjectorCaps.SEQUENCE not in pj.capabilities():
        with pytest.raises(ValueError, match="no hardware sequencer"):
            pj.start_sequence([0, 1])
        pj.show_index(4)
        assert np.array_equal(probe(), imgs[4])
        return
    order = [5, 0, 2]
    pj.start_sequence(order)
    with pytest.raises(DeviceStateError):
        pj.show(imgs[0])
    seen = []
    for _ in order:
        pulse()
        seen.append(np.array(probe()))
    assert all(np.array_equal(s, imgs[i]) for s, i in zip(seen, order))
    with pytest.raises(ValueError, match="not preloaded"):
        pj.start_sequence([99])
    pj.blank()
    assert not pj.sequence_running


def test_illumination_and_power_where_supported(projector):
    pj, _, _, _ = projector
    caps = pj.capabilities()
    if ProjectorCaps.ILLUMINATION_TIME in caps:
        pj.set_illumination(8333, 9800)
        assert pj.illumination_us == 8333
    else:
        with pytest.raises(ValueError, match="no settable illumination"):
            pj.set_illumination(8333)
    if ProjectorCaps.POWER in caps:
        pj.set_power(0.25)
        assert pj.power == pytest.approx(0.25)
        with pytest.raises(ValueError, match="within 0..1"):
            pj.set_power(1.5)
    else:
        with pytest.raises(ValueError, match="no settable power"):
            pj.set_power(0.5)


def test_presenter_without_window_and_without_confirmation():
    pj = PresenterProjector((8, 6)).open()
    with pytest.raises(DeviceError, match="no presenter window attached"):
        pj.show(np.zeros((6, 8), np.uint8))
    pj.attach_presenter(lambda req: None)             # never confirms
    with pytest.raises(DeviceTimeout, match="not confirmed as presented within 0.2 s"):
        pj.show(np.zeros((6, 8), np.uint8), timeout_s=0.2)
    pj.attach_presenter(None)
    pj.close()
