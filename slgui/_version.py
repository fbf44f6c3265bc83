"""The one place the package version is defined (read by setuptools, the GUI title,
reports and calibration files)."""
__version__ = "0.1.0"
