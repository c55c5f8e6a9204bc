"""Light fields from procedural materials (paper section 4).

A grid of cameras on a plane (`camera_plane.CameraGrid`, the HCI 4D light-field benchmark
convention), shading under fixed scene lights written against the arithmetic interface
(`shading`), a 4D sampler over (u, v, s, t) boxes (`sampler4d.LightFieldSampler`), adaptive
4D refinement with view-independence detection (`refine4d`), and the outputs: a multi-part
EXR with one UV texture per view, PNGs, bounds, HCI `parameters.cfg`, stats.json
(`outputs`). See docs/lightfield.md. No bpy: the Blender side (scene lights, EEVEE view
renders, the preview) is in `blender/`, the job in `jobs.lightfield`.
"""

from __future__ import annotations

from .camera_plane import CameraGrid
from .shading import Light, Lighting

__all__ = ["CameraGrid", "Light", "Lighting"]
