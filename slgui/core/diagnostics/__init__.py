"""Diagnostics calculators (Qt-free): vibration (eq. 35, accelerometer spectra) and
one-pixel line trials (thesis figs. 76/83). The GUI's diagnostics panels plot these."""
from .line_trial import LineTrials, analyze_line_trials, line_profile_positions
from .vibration import (G, AccelRecording, Spectrum, VibrationPeak, VibrationSummary,
                        acceleration_spectrum, displacement_amplitude, find_vibration_peaks,
                        parse_accelerometer_csv, pixel_error, summarize_vibration)

__all__ = ["LineTrials", "analyze_line_trials", "line_profile_positions", "G",
           "AccelRecording", "Spectrum", "VibrationPeak", "VibrationSummary",
           "acceleration_spectrum", "displacement_amplitude", "find_vibration_peaks",
           "parse_accelerometer_csv", "pixel_error", "summarize_vibration"]
