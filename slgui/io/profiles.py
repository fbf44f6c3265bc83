"""Rig profiles: versioned TOML files that choose drivers and their parameters.

A profile names one driver per role (``camera``, ``projector``, ``trigger``, ``stage``,
``focus``; ``driver = "none"`` or an absent table = not fitted) and carries the timing
(``[sync]``), acquisition defaults (``[acquisition]``), the calibration (``[calibration]``)
and, for twin/emulated rigs, the digital twin (``[twin]``). Bundled profiles live in
``resources/profiles`` (``macro-twin`` is the default). This module checks the *schema*;
``slgui.devices.registry.check_profile`` checks driver names and their parameters.
"""
from __future__ import annotations

import copy
import os
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .resources import profile_path

__all__ = ["RigProfile", "load_profile", "parse_profile", "PROFILE_FORMAT", "PROFILE_VERSION",
           "ROLES", "DEFAULT_PROFILE"]

PROFILE_FORMAT = "slgui-rig-profile"
PROFILE_VERSION = 1
DEFAULT_PROFILE = "macro-twin"
ROLES = ("camera", "projector", "trigger", "stage", "focus")
_TOP = {"format", "version", "name", "description", "twin", "calibration", "sync",
        "acquisition", *ROLES}
_SYNC = {"exposure_us": float, "illumination_us": float, "pulse_width_us": float,
         "period_us": float, "trigger_delay_us": float, "readout_us": float,
         "overlapped_readout": bool, "projector_gap_us": float}
_ACQ = {"mode": str, "averages": int, "frame_timeout_s": float, "settle_frames": int,
        "ring_frames": int, "present_timeout_s": float}
_ACQ_MODES = ("auto", "hardware", "software", "freerun")
_TWIN = {"kind": str, "camera": str, "seed": int, "scene": str, "scene_params": dict,
         "exposure_ref_us": float, "params": dict}
_CAL = {"rig": str}


@dataclass(frozen=True)
class RigProfile:
    name: str
    description: str = ""
    devices: dict = field(default_factory=dict)     # role -> {"driver": str, **params}
    sync: dict = field(default_factory=dict)
    acquisition: dict = field(default_factory=dict)
    twin: dict | None = None
    calibration: dict = field(default_factory=dict)
    path: Path | None = None
    version: int = PROFILE_VERSION

    def driver(self, role: str) -> str:
        d = self.devices.get(role)
        return "none" if d is None else d["driver"]

    def params(self, role: str) -> dict:
        d = dict(self.devices.get(role) or {})
        d.pop("driver", None)
        return d

    @property
    def uses_twin(self) -> bool:
        return self.twin is not None

    def acq(self, key: str, default=None):
        return self.acquisition.get(key, default)

    def to_dict(self) -> dict:
        d = {"format": PROFILE_FORMAT, "version": self.version, "name": self.name,
             "description": self.description, "sync": dict(self.sync),
             "acquisition": dict(self.acquisition), "calibration": dict(self.calibration)}
        if self.twin is not None:
            d["twin"] = copy.deepcopy(self.twin)
        for role, spec in self.devices.items():
            d[role] = copy.deepcopy(spec)
        return d

    def resolve(self, relative: str) -> Path:
        """A path from the profile, relative to the profile's folder."""
        p = Path(os.path.expanduser(relative))
        if not p.is_absolute() and self.path is not None:
            p = self.path.parent / p
        return p


def _typed(where: str, table, schema: dict) -> dict:
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table")
    out = {}
    for k, v in table.items():
        if k not in schema:
            raise ValueError(f"{where}: unknown key {k!r} (allowed: {', '.join(sorted(schema))})")
        t = schema[k]
        if t is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, t) or (t in (int, float) and isinstance(v, bool)):
            raise ValueError(f"{where}.{k} must be {t.__name__}, got {type(v).__name__} {v!r}")
        out[k] = v
    return out


def parse_profile(data: dict, path: Path | None = None) -> RigProfile:
    """Validate a profile's parsed TOML (schema level) and build a :class:`RigProfile`."""
    where = str(path) if path else "rig profile"
    if not isinstance(data, dict):
        raise ValueError(f"{where}: not a TOML table")
    fmt = data.get("format")
    if fmt != PROFILE_FORMAT:
        raise ValueError(f"{where}: format must be {PROFILE_FORMAT!r}, got {fmt!r}")
    ver = data.get("version")
    if not isinstance(ver, int) or isinstance(ver, bool):
        raise ValueError(f"{where}: version must be an integer")
    if ver > PROFILE_VERSION:
        raise ValueError(f"{where}: profile version {ver} is newer than this slgui supports "
                         f"({PROFILE_VERSION}); update slgui")
    if ver < 1:
        raise ValueError(f"{where}: bad profile version {ver}")
    unknown = set(data) - _TOP
    if unknown:
        raise ValueError(f"{where}: unknown table/key {sorted(unknown)[0]!r} "
                         f"(allowed: {', '.join(sorted(_TOP))})")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}: name must be a non-empty string")
    devices = {}
    for role in ROLES:
        spec = data.get(role)
        if spec is None:
            continue
        if not isinstance(spec, dict):
            raise ValueError(f"{where}: [{role}] must be a table")
        drv = spec.get("driver")
        if not isinstance(drv, str) or not drv:
            raise ValueError(f"{where}: [{role}] needs driver = \"...\"")
        if drv != "none":
            devices[role] = copy.deepcopy(spec)
    for role in ("camera", "projector"):
        if role not in devices:
            raise ValueError(f"{where}: a rig needs a [{role}] with a driver")
    sync = _typed(f"{where}: [sync]", data.get("sync", {}), _SYNC)
    acq = _typed(f"{where}: [acquisition]", data.get("acquisition", {}), _ACQ)
    if acq.get("mode", "auto") not in _ACQ_MODES:
        raise ValueError(f"{where}: [acquisition].mode must be one of {_ACQ_MODES}")
    if acq.get("averages", 1) < 1:
        raise ValueError(f"{where}: [acquisition].averages must be >= 1")
    for k in ("frame_timeout_s", "present_timeout_s"):
        if k in acq and not acq[k] > 0:
            raise ValueError(f"{where}: [acquisition].{k} must be > 0")
    twin = data.get("twin")
    if twin is not None:
        twin = _typed(f"{where}: [twin]", twin, _TWIN)
        if twin.get("kind", "macro") not in ("macro", "micro"):
            raise ValueError(f"{where}: [twin].kind must be 'macro' or 'micro'")
    uses_twin_driver = any(spec["driver"] in ("twin",) or str(spec["driver"]).startswith("emulated")
                           for spec in devices.values())
    if uses_twin_driver and twin is None:
        raise ValueError(f"{where}: twin/emulated drivers need a [twin] table")
    cal = _typed(f"{where}: [calibration]", data.get("calibration", {}), _CAL)
    if twin is None and "rig" not in cal:
        raise ValueError(f"{where}: a real rig needs [calibration].rig = \"path/to/rig.json\"")
    return RigProfile(name=name, description=str(data.get("description", "")), devices=devices,
                      sync=sync, acquisition=acq, twin=twin, calibration=cal, path=path,
                      version=ver)


def load_profile(name_or_path: str | os.PathLike = DEFAULT_PROFILE) -> RigProfile:
    """Load a bundled profile by name or a profile file; errors name file and key."""
    path = profile_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: invalid TOML: {e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: unreadable: {e}") from None
    return parse_profile(data, path.resolve())
