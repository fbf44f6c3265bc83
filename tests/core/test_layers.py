"""The Qt-free layers import with PySide6 (and every Qt binding) unavailable."""
import subprocess
import sys

CODE = r"""
import sys, importlib, pkgutil
for m in ("PySide6", "PyQt5", "PyQt6", "shiboken6", "pyqtgraph", "pyvistaqt"):
    sys.modules[m] = None          # makes "import PySide6" raise ImportError
import slgui
bad = []
for layer in ("slgui.core", "slgui.sim", "slgui.io", "slgui.devices", "slgui.engine", "slgui.cli"):
    pkg = importlib.import_module(layer)
    for info in pkgutil.walk_packages(pkg.__path__, layer + "."):
        try:
            importlib.import_module(info.name)
        except ImportError as e:
            bad.append(f"{info.name}: {e}")
loaded = [m for m in sys.modules if m.split('.')[0] in ("PySide6", "pyqtgraph", "pyvistaqt") and sys.modules[m] is not None]
print("BAD", bad)
print("QT", loaded)
sys.exit(1 if bad or loaded else 0)
"""


def test_qt_free_layers_import_without_qt():
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_blocking_really_blocks_qt():
    code = "import sys; sys.modules['PySide6'] = None\ntry:\n import PySide6\nexcept ImportError:\n sys.exit(0)\nsys.exit(1)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
