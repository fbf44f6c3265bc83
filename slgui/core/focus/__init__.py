"""Focus stacks: focus measures, slice alignment, selective fusion, depth from focus
(thesis 5.4-5.5 and Appendix A)."""
from .align import MOTIONS, AlignedStack, align_stack, apply_warp, estimate_warp
from .depth import FocusDepth, depth_from_focus, index_to_position
from .fuse import FocusSelection, as_stack, fuse_frames, fuse_stack, select_focus
from .pyramid import PyramidSelection, fuse_pyramid, select_pyramid
from .measures import (MEASURES, focus_measure, modified_laplacian, normalized_variance,
                       tenengrad, to_grey)

__all__ = ["MOTIONS", "AlignedStack", "align_stack", "apply_warp", "estimate_warp",
           "FocusDepth", "depth_from_focus", "index_to_position", "FocusSelection", "as_stack",
           "fuse_frames", "fuse_stack", "select_focus", "MEASURES", "focus_measure",
           "modified_laplacian", "normalized_variance", "tenengrad", "to_grey",
           "PyramidSelection", "fuse_pyramid", "select_pyramid"]
