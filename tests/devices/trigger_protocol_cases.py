"""Protocol v1 round trips of the trigger firmware (PROTOCOL.md), run over real pyserial
against both the Python emulator and the sketch compiled for the host."""
from __future__ import annotations

import time

import serial

CASES = [
    ("*IDN?", lambda r: r.startswith("OK slgui-trigger,") and r.count(",") == 3),
    ("VER?", lambda r: r == "OK 1.0.0"),
    ("PROTO?", lambda r: r == "OK 1"),
    ("STATUS?", lambda r: r == "OK IDLE 0 0 10 6250 0"),
    ("WIDTH 20", lambda r: r == "OK"),
    ("width?", lambda r: r == "OK 20"),                    # case-insensitive
    ("PERIOD 9800", lambda r: r == "OK"),
    ("PERIOD?", lambda r: r == "OK 9800"),
    ("COUNT 3", lambda r: r == "OK"),
    ("DELAY 100", lambda r: r == "OK"),
    ("DELAY?", lambda r: r == "OK 100"),
    ("FOO", lambda r: r == "ERR 1 unknown command"),
    ("WIDTH", lambda r: r == "ERR 2 bad argument"),
    ("WIDTH -5", lambda r: r == "ERR 2 bad argument"),
    ("WIDTH 1x", lambda r: r == "ERR 2 bad argument"),
    ("WIDTH 5 6", lambda r: r == "ERR 2 bad argument"),
    ("STOP now", lambda r: r == "ERR 2 bad argument"),
    ("WIDTH 0", lambda r: r == "ERR 3 out of range"),
    ("PERIOD 99", lambda r: r == "ERR 3 out of range"),
    ("WIDTH 9800", lambda r: r == "ERR 6 width >= period"),
    ("DELAY 9781", lambda r: r == "ERR 7 delay too large"),
    ("ERR?", lambda r: r == "OK 7"),
    ("ERR?", lambda r: r == "OK 0"),
    ("X" * 80, lambda r: r == "ERR 5 line too long"),
    ("PERIOD 1000", lambda r: r == "OK"),
    ("COUNT 4", lambda r: r == "OK"),
    ("ARM", lambda r: r == "OK"),
    ("STATUS?", lambda r: r.startswith("OK ARMED 0 4 20 1000 100")),
    ("WIDTH 30", lambda r: r == "ERR 4 busy"),
    ("STOP", lambda r: r == "OK"),
    ("START", lambda r: r == "OK"),
]


def talk(ser: serial.Serial, line: str, timeout: float = 2.0) -> str:
    ser.reset_input_buffer()
    ser.write(line.encode("ascii") + b"\n")
    ser.flush()
    end = time.monotonic() + timeout
    buf = b""
    while not buf.endswith(b"\n") and time.monotonic() < end:
        buf += ser.read_until(b"\n")
    return buf.decode("ascii").rstrip("\r\n")


def run_cases(port: str) -> list[str]:
    """Returns the failures (empty list = all round trips as documented)."""
    failures = []
    with serial.Serial(port, 115200, timeout=0.5) as ser:
        for cmd, ok in CASES:
            r = talk(ser, cmd)
            if not ok(r):
                failures.append(f"{cmd[:20]!r} -> {r!r}")
        # the counted train of 4 pulses finishes on its own
        end = time.monotonic() + 5.0
        st = ""
        while time.monotonic() < end:
            st = talk(ser, "STATUS?")
            if st.startswith("OK DONE"):
                break
            time.sleep(0.01)
        if st != "OK DONE 4 4 20 1000 100":
            failures.append(f"counted train: {st!r}")
    return failures
