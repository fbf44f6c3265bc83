"""DLPC350 USB-HID framing and command set (TI DLPU010, "DLPC350 Programmer's Guide").

A HID report is 64 bytes (65 with the leading report id 0 on write). Every message starts
with a 4-byte header ::

    byte 0  flags: bit 7 rw (1 = read), bit 6 reply wanted, bit 5 nack (error),
                   bits 2..0 destination (0 = projector control)
    byte 1  sequence number (echoed in the reply)
    byte 2-3 length, little endian: bytes after the header
             (write/read request: 2 command bytes + payload; read reply: data bytes)

followed, in requests, by the 16-bit command as ``CMD3, CMD2`` (the guide writes commands
as CMD2 CMD3, e.g. 0x1A 0x1B = "Display Mode Selection"; the wire is little endian) and
the payload. Messages longer than one report continue in further 64-byte reports that
carry raw bytes only. A write with the reply bit gets an ACK report (nack bit on error);
a read gets a reply whose data follow the header directly.

Command codes used are listed in :data:`CMD` (USB CMD2 CMD3 from the guide's table).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from ..errors import DeviceError, ProtocolError

__all__ = ["CMD", "REPORT_SIZE", "VID", "PID", "Header", "encode_request", "decode_header",
           "DLPC350Error", "MIN_EXPOSURE_US", "LUT_VALID_BITS", "HEADER_SIZE"]

VID = 0x0451               # Texas Instruments
PID = 0x6401               # DLPC350 (LightCrafter 4500)
REPORT_SIZE = 64
HEADER_SIZE = 4
FLAG_READ = 0x80
FLAG_REPLY = 0x40
FLAG_NACK = 0x20

#: name -> (16-bit command, write payload length or None = variable)
CMD = {
    "POWER_CONTROL": (0x0200, 1),   # 0 normal, 1 standby
    "GET_VERSION": (0x0205, 0),     # read: app, API, SW config, seq config versions (4 x u32)
    "STATUS_HW": (0x1A0A, 0),       # read: hardware status byte
    "STATUS_SYS": (0x1A0B, 0),      # read: system status byte
    "STATUS_MAIN": (0x1A0C, 0),     # read: main status byte
    "LED_ENABLE": (0x1A07, 1),      # bit 3 auto (sequencer controls LEDs), bits 2..0 B,G,R
    "LED_CURRENT": (0x0B01, 3),     # red, green, blue current (PWM, 0..255)
    "LUT_VALID": (0x1A1A, 1),       # write 0 = validate; read: status bits (LUT_VALID_BITS)
    "DISP_MODE": (0x1A1B, 1),       # 0 video mode, 1 pattern mode
    "TRIG_OUT1_CTL": (0x1A1D, 3),   # invert, rising delay, falling delay (107.2 ns steps)
    "PAT_DISP_MODE": (0x1A22, 1),   # pattern data source: 0 video port, 3 internal flash
    "PAT_TRIG_MODE": (0x1A23, 1),   # 0 VSYNC, 1 internal/external (TRIG_IN_1/2), 2, 3, 4
    "PAT_START_STOP": (0x1A24, 1),  # 0 stop, 1 pause, 2 start
    "PAT_EXPO_PRD": (0x1A29, 8),    # exposure us (u32), frame period us (u32)
    "PAT_CONFIG": (0x1A31, 4),      # LUT entries-1, repeat, patterns-1, images-1
    "MBOX_ADDRESS": (0x1A32, 1),    # offset in the open mailbox
    "MBOX_CONTROL": (0x1A33, 1),    # 0 close, 1 image LUT, 2 pattern LUT, 3 var. exposure
    "MBOX_DATA": (0x1A34, None),    # LUT data (pattern LUT: 3 bytes/entry; image LUT: 1)
    "TRIG_IN1_DELAY": (0x1A35, 4),  # u32 delay of TRIG_IN_1
    "IMAGE_LOAD": (0x1A39, 1),      # load flash image into the buffer and show it
    "NUM_IMAGE_IN_FLASH": (0x1A42, 0),  # read: number of images in flash
}
CODE_TO_NAME = {code: name for name, (code, _) in CMD.items()}

#: minimum pattern exposure (us) per bit depth, DLPC350 programmer's guide
MIN_EXPOSURE_US = {1: 235, 2: 700, 3: 1570, 4: 1700, 5: 2000, 6: 2500, 7: 4500, 8: 8333}

#: LUT_VALID read-back bits
LUT_VALID_BITS = {
    0: "selected exposure or frame period settings are invalid",
    1: "selected pattern numbers in LUT are invalid",
    2: "warning: continued output trigger overlaps black vector",
    3: "warning: post-vector was not inserted prior to external triggered vector",
    4: "warning: frame period or exposure difference is less than 230 us",
}
LUT_VALID_BUSY = 0x80
LUT_VALID_ERRORS = 0x03


class DLPC350Error(DeviceError):
    """The DLPC350 refused a command (nack) or reported an invalid sequence."""


@dataclass(frozen=True)
class Header:
    flags: int
    seq: int
    length: int

    @property
    def read(self) -> bool:
        return bool(self.flags & FLAG_READ)

    @property
    def reply(self) -> bool:
        return bool(self.flags & FLAG_REPLY)

    @property
    def nack(self) -> bool:
        return bool(self.flags & FLAG_NACK)


def encode_request(cmd: str, payload: bytes = b"", *, read: bool = False, reply: bool = True,
                   seq: int = 0) -> list[bytes]:
    """The 64-byte reports of one request (without the report id byte)."""
    if cmd not in CMD:
        raise ValueError(f"unknown DLPC350 command {cmd!r}")
    code, plen = CMD[cmd]
    if not read and plen is not None and len(payload) != plen:
        raise ValueError(f"{cmd} takes {plen} payload bytes, got {len(payload)}")
    text = struct.pack("<H", code) + bytes(payload)
    if len(text) > 512:
        raise ValueError(f"{cmd}: message of {len(text)} bytes exceeds 512")
    flags = (FLAG_READ if read else 0) | (FLAG_REPLY if (reply or read) else 0)
    first = struct.pack("<BBH", flags, seq & 0xFF, len(text)) + text[: REPORT_SIZE - HEADER_SIZE]
    reports = [first.ljust(REPORT_SIZE, b"\0")]
    rest = text[REPORT_SIZE - HEADER_SIZE:]
    while rest:
        reports.append(rest[:REPORT_SIZE].ljust(REPORT_SIZE, b"\0"))
        rest = rest[REPORT_SIZE:]
    return reports


def decode_header(report: bytes) -> Header:
    if len(report) < HEADER_SIZE:
        raise ProtocolError(f"DLPC350: short HID report ({len(report)} bytes)")
    flags, seq, length = struct.unpack_from("<BBH", report, 0)
    if length > 512:
        raise ProtocolError(f"DLPC350: reply length {length} exceeds 512 (garbled report)")
    return Header(flags, seq, length)


def lut_valid_problems(status: int) -> list[str]:
    return [text for bit, text in LUT_VALID_BITS.items() if status & (1 << bit)]
