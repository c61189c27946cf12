"""The colours of the scene, one palette for every picture of it: each backend's renderer (the PNG frames of
`lacectl demo --render`) and the 3-D replay page. RGBA, each channel in [0, 1]; per arm, left then right.
Colours are for the eye only: no engine reads them in its physics.
"""
from __future__ import annotations

LACE = {"left": (0.85, 0.2, 0.15, 1.0), "right": (0.15, 0.35, 0.85, 1.0)}      # red, blue
GRIPPER = {"left": (0.9, 0.75, 0.2, 1.0), "right": (0.2, 0.75, 0.4, 1.0)}     # yellow, green
FINGER = (0.3, 0.3, 0.3, 1.0)
SHOE = (0.55, 0.4, 0.25, 1.0)
CONNECTOR = (0.6, 0.6, 0.6, 1.0)


def hex_rgb(rgba) -> int:
    """An RGBA colour as 0xRRGGBB (three.js, the replay page)."""
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b
