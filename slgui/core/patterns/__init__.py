"""Pattern generation: N-step fringes, multi-frequency, CRT and Gray-code sets (thesis ch. 3, 4.3)."""
from .lut import IntensityLUT
from .presets import PRESETS, crt_set, graycode_ps_set, graycode_set, make_preset, multifreq_set
from .render import render_all, render_frame, render_linear
from .spec import Channel, FrameSpec, PatternSet, Stage, default_shifts, gray_frames, phase_frames

__all__ = ["IntensityLUT", "PRESETS", "make_preset", "multifreq_set", "crt_set",
           "graycode_ps_set", "graycode_set", "render_all", "render_frame", "render_linear",
           "Channel", "FrameSpec", "PatternSet", "Stage", "default_shifts", "gray_frames",
           "phase_frames"]
