# PyInstaller spec: one-folder build of slgui (GUI + CLI in one executable).
#   pyinstaller --noconfirm --clean installer/slgui.spec   (run from the repository root)
# Bundles Qt platform plugins, VTK/pyvista, OpenCV, numba/llvmlite, harvesters + the genicam
# GenTL consumer, matplotlib (reports), and the resources/ folder (docs, rig profiles,
# presets, firmware sketch, icons) as the package data of slgui_resources.
import os
from PyInstaller.utils.hooks import collect_all, collect_data_files, collect_submodules

import tempfile

root = os.path.abspath(os.getcwd())
datas, binaries, hidden = [], [], []
# app/ is installed as the package slgui_app through a path mapping that PyInstaller's
# module finder does not follow: give it a folder where app/ appears under that name
pkgs = tempfile.mkdtemp(prefix="slgui-pyi-")
os.symlink(os.path.join(root, "app"), os.path.join(pkgs, "slgui_app"))
for pkg in ("genicam", "harvesters", "pyvistaqt"):
    d, b, h = collect_all(pkg)
    datas += d
    binaries += b
    hidden += h
# pyqtgraph/pyvista: data files and code, but not their examples and notebook helpers
# (importing those during analysis needs a display, and the app never uses them)
skip = (".examples", ".jupyter", ".tests", ".demos")
for pkg in ("pyqtgraph", "pyvista"):
    datas += collect_data_files(pkg)
    hidden += collect_submodules(pkg, filter=lambda n: not any(k in n for k in skip))
hidden += collect_submodules("slgui") + collect_submodules("slgui_app")
hidden += collect_submodules("vtkmodules") + ["numba", "llvmlite", "scipy.optimize", "scipy.spatial",
                                              "serial.tools.list_ports", "platformdirs", "tomli_w"]
datas += [(os.path.join(root, "resources"), "slgui_resources")]
datas += collect_data_files("matplotlib")

a = Analysis(
    [os.path.join(root, "installer", "entry.py")],
    pathex=[pkgs, root],
    binaries=binaries,
    datas=datas,
    hiddenimports=hidden,
    excludes=["open3d", "trimesh", "pytest", "pytestqt", "tkinter", "IPython", "dash", "PyQt5", "PyQt6"],
    noarchive=False,
)
pyz = PYZ(a.pure)
exe = EXE(pyz, a.scripts, [], exclude_binaries=True, name="slgui", console=True,
          icon=os.path.join(root, "resources", "icons", "slgui.ico") if os.name == "nt" else None)
coll = COLLECT(exe, a.binaries, a.datas, name="slgui")
