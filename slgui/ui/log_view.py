"""Message log: engine messages and every error with where it happened and when."""
from __future__ import annotations

import datetime as _dt
import logging

from PySide6.QtGui import QFont
from PySide6.QtWidgets import QPlainTextEdit

from . import theme

__all__ = ["LogView"]


class LogView(QPlainTextEdit):
    def __init__(self, parent=None, max_lines: int = 2000):
        super().__init__(parent)
        self.setReadOnly(True)
        self.setMaximumBlockCount(max_lines)
        f = QFont("DejaVu Sans Mono")
        f.setStyleHint(QFont.StyleHint.Monospace)
        f.setPointSizeF(max(8.5, self.font().pointSizeF() - 0.5))
        self.setFont(f)
        self.setToolTip("Messages and errors (newest at the bottom)")
        self.errors = 0

    def add(self, level: int, source: str, message: str) -> None:
        t = _dt.datetime.now().strftime("%H:%M:%S")
        color = theme.ERROR if level >= logging.ERROR else theme.WARN if level >= logging.WARNING \
            else "#1d2935"
        if level >= logging.ERROR:
            self.errors += 1
        src = f"{source}: " if source else ""
        esc = (message.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))
        self.appendHtml(f"<span style='color:{theme.MUTED}'>{t}</span> "
                        f"<span style='color:{color}'>{src}{esc}</span>")

    def text(self) -> str:
        return self.toPlainText()
