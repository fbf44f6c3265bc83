"""Help: the documentation pages shipped in ``resources/docs`` (Markdown or HTML), shown in
an in-app browser (lab PCs often have no default browser configured)."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QUrl
from PySide6.QtGui import QDesktopServices
from PySide6.QtWidgets import (QDialog, QHBoxLayout, QListWidget, QListWidgetItem, QPushButton,
                               QSplitter, QTextBrowser, QVBoxLayout)

from ..io.resources import resources_root

__all__ = ["DocsBrowser", "doc_pages", "docs_dir", "page_title"]

_PREFERRED = ("operator", "guide", "readme", "index")


def docs_dir() -> Path:
    return resources_root() / "docs"


def page_title(p: Path) -> str:
    """First Markdown heading or HTML <title>, else the file name."""
    try:
        for line in p.read_text(encoding="utf-8").splitlines()[:40]:
            s = line.strip()
            if s.startswith("# "):
                return s[2:].strip()
            if "<title>" in s.lower():
                return s[s.lower().index("<title>") + 7:].split("<")[0].strip()
    except (OSError, UnicodeDecodeError):
        pass
    return p.stem.replace("-", " ").replace("_", " ")


def doc_pages() -> list[Path]:
    """Pages in ``resources/docs`` (guides first), ``.md`` and ``.html``."""
    d = docs_dir()
    pages = sorted([p for p in d.rglob("*") if p.suffix.lower() in (".md", ".html", ".htm")])

    def rank(p: Path):
        n = p.stem.lower()
        return (next((i for i, k in enumerate(_PREFERRED) if k in n), len(_PREFERRED)), str(p))
    return sorted(pages, key=rank)


class DocsBrowser(QDialog):
    def __init__(self, parent=None, page: Path | None = None):
        super().__init__(parent)
        self.setWindowTitle("slgui documentation")
        self.resize(1000, 720)
        lay = QVBoxLayout(self)
        split = QSplitter()
        self.index = QListWidget()
        self.index.setMaximumWidth(280)
        self.view = QTextBrowser()
        self.view.setOpenExternalLinks(False)
        self.view.setOpenLinks(False)
        self.view.anchorClicked.connect(self._link)
        split.addWidget(self.index)
        split.addWidget(self.view)
        split.setStretchFactor(1, 1)
        lay.addWidget(split, 1)
        row = QHBoxLayout()
        row.addStretch(1)
        folder = QPushButton("Open docs folder")
        folder.setToolTip(str(docs_dir()))
        folder.clicked.connect(lambda: QDesktopServices.openUrl(QUrl.fromLocalFile(str(docs_dir()))))
        close = QPushButton("Close")
        close.clicked.connect(self.close)
        row.addWidget(folder)
        row.addWidget(close)
        lay.addLayout(row)
        self.pages = doc_pages()
        for p in self.pages:
            it = QListWidgetItem(page_title(p))
            it.setToolTip(str(p.relative_to(docs_dir())))
            self.index.addItem(it)
        self.index.currentRowChanged.connect(lambda i: self.open_page(self.pages[i]) if i >= 0 else None)
        self.current: Path | None = None
        if self.pages:
            start = page if page in self.pages else self.pages[0]
            self.index.setCurrentRow(self.pages.index(start))
        else:
            self.view.setPlainText(f"No documentation pages found in {docs_dir()}")

    def open_page(self, p: Path) -> None:
        text = p.read_text(encoding="utf-8", errors="replace")
        self.view.document().setBaseUrl(QUrl.fromLocalFile(str(p)))
        if p.suffix.lower() == ".md":
            self.view.setMarkdown(text)
        else:
            self.view.setHtml(text)
        self.current = p
        self.setWindowTitle(f"slgui documentation — {page_title(p)}")

    def _link(self, url: QUrl) -> None:
        if url.isLocalFile() or url.isRelative():
            target = Path(self.current.parent if self.current else docs_dir()) / url.path() \
                if url.isRelative() else Path(url.toLocalFile())
            target = target.resolve()
            if target in [p.resolve() for p in self.pages]:
                i = [p.resolve() for p in self.pages].index(target)
                self.index.setCurrentRow(i)
                return
        QDesktopServices.openUrl(url)
