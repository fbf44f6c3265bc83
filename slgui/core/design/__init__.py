"""System design calculators (thesis eqs. 8-16, 27-34): layout, DOF/FOV, microscope optics,
camera selection. Qt-free; the GUI's system-design panel is built on these."""
from .camera_selection import CameraError, CameraSpec, camera_error, rank_cameras
from .microscope import (Demagnification, camera_magnification, circle_of_confusion,
                         projector_demagnification, reverse_lens_back_focal,
                         reverse_lens_demagnification)
from .triangulation import (THESIS_TABLE1, THESIS_TABLE1_PROVENANCE, THESIS_TABLE2,
                            ComponentDesign, Configuration, LayoutInputs, Optics, configure,
                            depth_of_field, field_of_view)

__all__ = ["CameraError", "CameraSpec", "camera_error", "rank_cameras", "Demagnification",
           "camera_magnification", "circle_of_confusion", "projector_demagnification",
           "reverse_lens_back_focal", "reverse_lens_demagnification", "THESIS_TABLE1",
           "THESIS_TABLE1_PROVENANCE", "THESIS_TABLE2", "ComponentDesign", "Configuration",
           "LayoutInputs", "Optics", "configure", "depth_of_field", "field_of_view"]
