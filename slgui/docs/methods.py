"""Methods page: every thesis equation implemented, and the function(s) implementing it.

Docstrings name the equations they implement ("eq. 7", "eqs 20-22", "eqs. 41-44"); this
module walks the package sources with :mod:`ast`, collects those references and renders a
table from equation number to implementing object.
"""
from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

__all__ = ["EQUATIONS", "equation_index", "methods_page"]

# short names of the thesis' numbered equations (W.-H. Chang 2014)
EQUATIONS = {
    3: "phase-shifted fringe I1 (shift -2pi/3)", 4: "fringe I2 (no shift)",
    5: "fringe I3 (shift +2pi/3)", 6: "wrapped phase of three-step phase shifting",
    7: "two-frequency temporal unwrapping", 8: "camera projection length M",
    9: "projector projection length P", 10: "projector horizontal tilt",
    11: "camera vertical tilt", 12: "projector working distance", 13: "camera working distance",
    14: "near depth of field", 15: "far depth of field", 16: "field of view",
    17: "camera extrinsic matrix", 18: "projector extrinsic matrix",
    19: "optimal fringe angle", 20: "CRT congruence coefficient e1", 21: "CRT coefficient e2",
    22: "absolute phase by the Chinese remainder theorem", 23: "world to sensor transform",
    24: "measurement error vectors", 25: "inverse-distance weights", 26: "compensation value",
    27: "projector de-magnification", 28: "smallest camera intensity unit",
    29: "camera sensitivity per projector grey level", 30: "hardware error effect",
    31: "error with quantum efficiency", 32: "circle of confusion (diffraction)",
    33: "camera magnification", 34: "reverse-lens de-magnification",
    35: "vibration displacement from acceleration", 36: "microscope object distance t_z",
    37: "microscope magnification", 38: "pinhole projection u", 39: "pinhole projection v",
    40: "rigid body transformation", 41: "radial distortion u", 42: "radial distortion v",
    43: "pixel coordinate u", 44: "pixel coordinate v",
    45: "camera perspective projection (linear system)", 46: "projector perspective projection",
    47: "camera projection with microscope parameters",
    48: "projector projection with microscope parameters",
    49: "joint camera-projector reprojection error (LM)",
}

_REF = re.compile(r"\beqs?\.?\s*\(?(\d{1,2})(?:\s*(?:-|–|to|and|,)\s*(\d{1,2}))?", re.I)


def _numbers(text: str) -> set[int]:
    out = set()
    for m in _REF.finditer(text):
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) else a
        if b < a or b - a > 12:
            b = a
        out.update(n for n in range(a, b + 1) if n in EQUATIONS)
    return out


def equation_index(root: Path | None = None) -> dict[int, list[str]]:
    """``{equation: ["slgui.module.function", ...]}`` from the package's docstrings."""
    root = root or Path(__file__).resolve().parents[1]
    index: dict[int, set[str]] = defaultdict(set)
    for path in sorted(root.rglob("*.py")):
        top = path.relative_to(root).parts[:1]
        if top in (("ui",), ("docs",)) or path.name.startswith("test"):
            continue
        mod = "slgui." + ".".join(path.relative_to(root).with_suffix("").parts)
        mod = mod.removesuffix(".__init__")
        try:
            tree = ast.parse(path.read_text(encoding="utf-8"))
        except (SyntaxError, UnicodeDecodeError):
            continue
        doc = ast.get_docstring(tree) or ""
        for n in _numbers(doc):
            index[n].add(mod)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
                d = ast.get_docstring(node) or ""
                if node.name.startswith("_") and not d:
                    continue
                for n in _numbers(d):
                    index[n].add(f"{mod}.{node.name}")
    # a module listed next to its own functions adds nothing
    out = {}
    for n, names in index.items():
        keep = sorted(x for x in names if not any(y != x and y.startswith(x + ".") for y in names))
        out[n] = keep
    return out


def methods_page() -> str:
    idx = equation_index()
    lines = ["# Methods: thesis equations and where slgui implements them", "",
             "Generated from the docstrings (`python -m slgui.docs.build`). Equation numbers are",
             "those of W.-H. Chang, *Design, Development, and Calibration of a 3D Sensory System",
             "for Surface Profiling of 3D Micro-Scale Parts*, MASc thesis, University of Toronto,",
             "2014. `grep -rn \"eq. N\" slgui` finds the same places.", "",
             "| eq. | what | implemented in |", "|---|---|---|"]
    for n in sorted(EQUATIONS):
        where = ", ".join(f"`{x}`" for x in idx.get(n, [])) or "—"
        lines.append(f"| {n} | {EQUATIONS[n]} | {where} |")
    missing = [n for n in EQUATIONS if n not in idx]
    lines += ["", f"{len(EQUATIONS) - len(missing)} of {len(EQUATIONS)} equations are implemented"
              + (f"; not referenced: {', '.join(map(str, missing))}." if missing else ".")]
    return "\n".join(lines) + "\n"
