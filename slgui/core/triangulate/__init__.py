"""Triangulation: camera rays against projector planes/rays (point maps in mm, camera frame)."""
from .planes import PointMap, triangulate, triangulate_coordinate, triangulate_rays

__all__ = ["PointMap", "triangulate", "triangulate_coordinate", "triangulate_rays"]
