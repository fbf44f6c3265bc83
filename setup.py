"""Package layout: ``slgui`` (library), ``app/`` installed as ``slgui_app`` (application
entry and rig-profile composition) and ``resources/`` installed as ``slgui_resources``
(docs, rig profiles, presets, firmware, icons)."""
from setuptools import find_packages, setup

packages = find_packages(include=["slgui", "slgui.*"]) + ["slgui_app", "slgui_resources"]
setup(
    packages=packages,
    package_dir={"slgui_app": "app", "slgui_resources": "resources"},
    package_data={"slgui_resources": ["**/*"]},
    include_package_data=True,
)
