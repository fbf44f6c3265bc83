"""Form fields with units, ranges and tooltips, so every panel looks and behaves the same."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QDoubleSpinBox, QFormLayout, QLabel, QSpinBox, QWidget

__all__ = ["dspin", "ispin", "combo", "form", "value_label", "SPACING", "MARGIN"]

SPACING = 6
MARGIN = 8


def dspin(value: float, lo: float, hi: float, suffix: str = "", decimals: int = 2,
          step: float | None = None, tip: str = "", parent: QWidget | None = None) -> QDoubleSpinBox:
    """A double spin box; ``suffix`` is the unit (e.g. ``" mm"``, ``" us"``)."""
    w = QDoubleSpinBox(parent)
    w.setRange(lo, hi)
    w.setDecimals(decimals)
    w.setSingleStep(step if step is not None else max(10 ** -decimals, (hi - lo) / 100))
    w.setValue(value)
    if suffix:
        w.setSuffix(suffix)
    w.setKeyboardTracking(False)
    w.setAccelerated(True)
    if tip:
        w.setToolTip(tip)
    return w


def ispin(value: int, lo: int, hi: int, suffix: str = "", tip: str = "",
          parent: QWidget | None = None) -> QSpinBox:
    w = QSpinBox(parent)
    w.setRange(lo, hi)
    w.setValue(value)
    if suffix:
        w.setSuffix(suffix)
    w.setKeyboardTracking(False)
    if tip:
        w.setToolTip(tip)
    return w


def combo(items, current=None, tip: str = "", parent: QWidget | None = None) -> QComboBox:
    """``items``: strings or ``(label, data)`` pairs."""
    w = QComboBox(parent)
    for it in items:
        if isinstance(it, tuple):
            w.addItem(it[0], it[1])
        else:
            w.addItem(str(it), it)
    if current is not None:
        i = w.findData(current)
        if i >= 0:
            w.setCurrentIndex(i)
    if tip:
        w.setToolTip(tip)
    return w


def form(parent: QWidget | None = None) -> QFormLayout:
    f = QFormLayout(parent)
    f.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
    f.setHorizontalSpacing(10)
    f.setVerticalSpacing(SPACING)
    f.setLabelAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    f.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
    return f


def value_label(text: str = "-", tip: str = "") -> QLabel:
    """A read-only value (selectable, monospaced digits)."""
    w = QLabel(text)
    w.setObjectName("value")
    w.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    if tip:
        w.setToolTip(tip)
    return w
