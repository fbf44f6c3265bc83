"""Panels built by the other GUI work stream, loaded lazily: the diagnostics panels
(``slgui.ui.diagnostics``) and the calibration wizard (``slgui.ui.wizard``). Until a module
exists the main window simply does not offer it; a module that fails to import is reported
(the window still opens)."""
from __future__ import annotations

import importlib
import logging
from dataclasses import dataclass

__all__ = ["PanelSpec", "DIAGNOSTICS", "WIZARD", "load_class", "make_panel"]

log = logging.getLogger("slgui.ui.optional")


@dataclass(frozen=True)
class PanelSpec:
    key: str
    title: str
    module: str
    cls: str
    needs_bridge: bool
    tip: str


DIAGNOSTICS = (
    PanelSpec("intensity", "Intensity LUT", "slgui.ui.diagnostics", "IntensityPanel", True,
              "Projector-camera intensity response, linear fit and LUT (thesis 3.2.3)"),
    PanelSpec("vibration", "Vibration", "slgui.ui.diagnostics", "VibrationPanel", True,
              "One-pixel line trials and accelerometer spectra (thesis 5.3.3, eq 35)"),
    PanelSpec("design", "System design", "slgui.ui.diagnostics", "DesignPanel", False,
              "Triangulation and microscope design calculator (eqs 8-16, 27-34)"),
)
WIZARD = PanelSpec("wizard", "Calibration wizard", "slgui.ui.wizard", "CalibrationWizard", True,
                   "Step-by-step rig calibration (macro and micro)")


def load_class(spec: PanelSpec):
    """``(class, None)`` or ``(None, reason)``; reason ``None`` if the module is absent."""
    try:
        mod = importlib.import_module(spec.module)
    except ModuleNotFoundError as e:
        if e.name == spec.module or (e.name and spec.module.startswith(e.name + ".")):
            return None, None
        log.error("importing %s failed: %s", spec.module, e)
        return None, f"{spec.module} failed to import: {e}"
    except Exception as e:          # a broken module must not take the window down
        log.exception("importing %s failed", spec.module)
        return None, f"{spec.module} failed to import: {e}"
    cls = getattr(mod, spec.cls, None)
    if cls is None:
        return None, None
    return cls, None


def make_panel(spec: PanelSpec, bridge, parent=None):
    """Instantiate a panel: ``(widget, None)``, ``(None, None)`` absent, ``(None, error)``."""
    cls, err = load_class(spec)
    if cls is None:
        return None, err
    try:
        w = cls(bridge, parent=parent) if spec.needs_bridge else cls(parent=parent)
    except Exception as e:
        log.exception("creating %s failed", spec.cls)
        return None, f"{spec.title}: {type(e).__name__}: {e}"
    return w, None
