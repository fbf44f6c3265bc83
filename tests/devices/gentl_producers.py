"""GenTL producers for the harvesters tests.

* ``viky.cti`` ships in the installed ``genicam`` (1.6.0) wheel: free-running devices.
* ``TLSimu.cti`` ships only in ``genicam`` 1.5.0 (TriggerMode + TriggerSoftware). It is a
  self-contained C library (RPATH $ORIGIN, needs only ``libVirtualFG.so`` beside it) and
  loads fine next to genicam 1.6 in one process. We fetch the 1.5.0 wheel once with the
  venv's own pip (``pip download genicam==1.5.0`` for CPython 3.11 / manylinux2014 —
  the .cti does not depend on the Python version), extract the two files into a cache
  folder (``$SLGUI_TEST_CACHE`` or ``~/.cache/slgui-tests``) and reuse them afterwards.
  Offline machines: set ``SLGUI_TLSIMU_CTI`` to an existing ``TLSimu.cti``.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import genicam

WHEEL_SPEC = "genicam==1.5.0"
_MEMBERS = ("genicam/TLSimu.cti", "genicam/libVirtualFG.so")


def viky_cti() -> str:
    p = Path(genicam.__file__).parent / "viky.cti"
    if not p.is_file():
        raise RuntimeError(f"viky.cti missing from the installed genicam wheel ({p})")
    return str(p)


def cache_dir() -> Path:
    base = os.environ.get("SLGUI_TEST_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "slgui-tests")
    return Path(base) / "genicam-1.5.0"


def tlsimu_cti() -> str:
    env = os.environ.get("SLGUI_TLSIMU_CTI")
    if env:
        if not Path(env).is_file():
            raise RuntimeError(f"SLGUI_TLSIMU_CTI={env} does not exist")
        return env
    if not sys.platform.startswith("linux"):
        raise RuntimeError("automatic TLSimu download is set up for Linux x86_64; "
                           "set SLGUI_TLSIMU_CTI to TLSimu.cti of your platform's genicam 1.5.0")
    out = cache_dir()
    cti = out / "TLSimu.cti"
    if cti.is_file() and (out / "libVirtualFG.so").is_file():
        return str(cti)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "pip", "download", WHEEL_SPEC, "--no-deps",
               "--only-binary=:all:", "--python-version", "3.11",
               "--platform", "manylinux2014_x86_64", "-d", tmp, "-q"]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        wheels = list(Path(tmp).glob("genicam-1.5.0-*.whl"))
        if r.returncode != 0 or not wheels:
            raise RuntimeError(f"could not download {WHEEL_SPEC} for TLSimu.cti: "
                               f"{(r.stderr or r.stdout).strip()[-400:]} "
                               f"(offline? set SLGUI_TLSIMU_CTI)")
        with zipfile.ZipFile(wheels[0]) as z:
            names = z.namelist()
            for member in _MEMBERS:
                src = next((n for n in names if n.endswith(member)), None)
                if src is None:
                    raise RuntimeError(f"{wheels[0].name} has no {member}")
                tmp_out = out / (Path(member).name + ".part")
                tmp_out.write_bytes(z.read(src))
                os.replace(tmp_out, out / Path(member).name)
    return str(cti)
