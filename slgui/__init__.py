"""slgui: structured-light 3D metrology workstation.

Layers (imports only go downwards; none below ``slgui.ui`` imports Qt):
``slgui.core`` (pure numpy/OpenCV algorithms) -> ``slgui.sim`` (digital twin) ->
``slgui.io`` (files) -> ``slgui.devices`` -> ``slgui.engine`` -> ``slgui.ui`` (Qt).
"""
from ._version import __version__

__all__ = ["__version__"]
