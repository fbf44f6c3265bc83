"""Look of the application: Fusion style, a calm light palette, one small stylesheet."""
from __future__ import annotations

from PySide6.QtGui import QColor, QFont, QPalette
from PySide6.QtWidgets import QApplication

__all__ = ["apply_theme", "ACCENT", "OK", "WARN", "ERROR", "MUTED", "status_color"]

ACCENT = "#1f5f99"
OK = "#1b7f3b"
WARN = "#9a6700"
ERROR = "#b3261e"
MUTED = "#6b7785"

_QSS = f"""
QMainWindow::separator {{ width: 4px; height: 4px; background: #d5dbe1; }}
QDockWidget {{ font-weight: 600; }}
QDockWidget::title {{ background: #e4e9ee; padding: 4px 8px; border-bottom: 1px solid #cfd6dd; }}
QGroupBox {{ font-weight: 600; border: 1px solid #cfd6dd; border-radius: 4px;
             margin-top: 14px; padding-top: 4px; }}
QGroupBox::title {{ subcontrol-origin: margin; left: 8px; padding: 0 4px; color: #2f3e4e; }}
QLabel#value {{ font-family: "DejaVu Sans Mono", "Consolas", monospace; color: #1d2935; }}
QLabel#error {{ color: {ERROR}; }}
QLabel#hint {{ color: {MUTED}; }}
QLabel#heading {{ font-weight: 600; color: #2f3e4e; }}
QPushButton {{ padding: 4px 12px; min-height: 22px; }}
QPushButton#primary {{ background: {ACCENT}; color: white; border: 1px solid #174a78;
                       border-radius: 3px; font-weight: 600; }}
QPushButton#primary:disabled {{ background: #9fb3c6; border-color: #9fb3c6; }}
QPushButton#danger {{ color: {ERROR}; font-weight: 600; }}
QPushButton#danger:disabled {{ color: #9aa5b1; }}
QProgressBar {{ border: 1px solid #cfd6dd; border-radius: 3px; text-align: center;
                background: #f4f6f8; min-height: 16px; }}
QProgressBar::chunk {{ background: {ACCENT}; }}
QTabBar::tab {{ padding: 5px 14px; }}
QToolBar {{ spacing: 4px; padding: 2px; border-bottom: 1px solid #cfd6dd; }}
QStatusBar QLabel {{ padding: 0 6px; }}
"""


def status_color(kind: str) -> str:
    return {"ok": OK, "warn": WARN, "error": ERROR}.get(kind, MUTED)


def apply_theme(app: QApplication) -> None:
    app.setStyle("Fusion")
    pal = QPalette()
    base = {
        QPalette.ColorRole.Window: "#f3f5f7", QPalette.ColorRole.WindowText: "#1d2935",
        QPalette.ColorRole.Base: "#ffffff", QPalette.ColorRole.AlternateBase: "#eef2f5",
        QPalette.ColorRole.Text: "#1d2935", QPalette.ColorRole.Button: "#e9edf1",
        QPalette.ColorRole.ButtonText: "#1d2935", QPalette.ColorRole.Highlight: ACCENT,
        QPalette.ColorRole.HighlightedText: "#ffffff", QPalette.ColorRole.ToolTipBase: "#fffbe6",
        QPalette.ColorRole.ToolTipText: "#1d2935", QPalette.ColorRole.PlaceholderText: MUTED,
        QPalette.ColorRole.Link: ACCENT,
    }
    for role, c in base.items():
        pal.setColor(role, QColor(c))
    for role in (QPalette.ColorRole.WindowText, QPalette.ColorRole.Text, QPalette.ColorRole.ButtonText):
        pal.setColor(QPalette.ColorGroup.Disabled, role, QColor("#9aa5b1"))
    app.setPalette(pal)
    f = app.font()
    if f.pointSizeF() < 9.5:
        f.setPointSizeF(9.5)
    app.setFont(QFont(f))
    app.setStyleSheet(_QSS)
