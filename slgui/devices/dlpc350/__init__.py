"""TI DLPC350 (DLP LightCrafter 4500) over USB-HID: pattern-sequence mode with hardware trigger.

``protocol``  packet framing and the command codes of TI's DLPC350 programmer's guide
``packing``   pattern images <-> 24-bit flash images (bit-plane layout of the guide)
``transport`` hidapi transport (real device) and the transport interface the fake implements
``driver``    :class:`DLPC350Projector`, a :class:`~slgui.devices.projector.Projector`
"""
from .driver import DLPC350Projector
from .protocol import DLPC350Error

__all__ = ["DLPC350Projector", "DLPC350Error"]
