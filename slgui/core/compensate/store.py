"""Compensation tables in the rig file and the pipeline's correction hooks.

Layout of the rig file's ``"compensation"`` key (kept verbatim in ``Rig.extra``)::

    "compensation": {
        "phase_lut": {"format": "slgui-phase-lut", ...},      # thesis 4.3.1
        "xyz":       {"format": "slgui-xyz-compensation", ...} # thesis 4.5, eqs. 23-26
    }

``slgui.core.pipeline.reconstruct`` calls :func:`corrections_from_rig` and applies each
object's ``apply_correspondence(corr, rig)`` before triangulation (phase LUT) and
``apply_points(pointmap, corr, rig)`` after it (XYZ table), in this order.
"""
from __future__ import annotations

from .phase_lut import PhaseErrorLUT
from .xyz import XYZCompensation

__all__ = ["KEY", "corrections_from_rig", "attach_compensation", "compensation_of"]

KEY = "compensation"


def compensation_of(rig) -> tuple[PhaseErrorLUT | None, XYZCompensation | None]:
    """The tables stored in ``rig`` (``None`` where absent)."""
    d = rig.extra.get(KEY) or {}
    if not isinstance(d, dict):
        raise ValueError("rig file: 'compensation' must be an object")
    unknown = set(d) - {"phase_lut", "xyz"}
    if unknown:
        raise ValueError(f"rig file: unknown compensation table(s) {sorted(unknown)}")
    lut = PhaseErrorLUT.from_dict(d["phase_lut"]) if d.get("phase_lut") else None
    xyz = XYZCompensation.from_dict(d["xyz"]) if d.get("xyz") else None
    return lut, xyz


def corrections_from_rig(rig) -> list:
    """Correction objects in application order (phase LUT, then XYZ)."""
    return [c for c in compensation_of(rig) if c is not None]


_KEEP = object()


def attach_compensation(rig, phase_lut=_KEEP, xyz=_KEEP):
    """A copy of ``rig`` with the given tables stored (``None`` removes one)."""
    d = dict(rig.extra.get(KEY) or {})
    if phase_lut is not _KEEP:
        if phase_lut is None:
            d.pop("phase_lut", None)
        else:
            d["phase_lut"] = phase_lut.to_dict()
    if xyz is not _KEEP:
        if xyz is None:
            d.pop("xyz", None)
        else:
            d["xyz"] = xyz.to_dict()
    extra = dict(rig.extra)
    if d:
        extra[KEY] = d
    else:
        extra.pop(KEY, None)
    return rig.with_(extra=extra)
