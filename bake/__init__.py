"""Adaptive texture baking with certified per-texel bounds, free of bpy.

``bake_texture(sampler, ...)`` (or ``BakeJob`` for driving in time slices) works
on any sampler of the contract ``shader_nodes.contract.UVSampler``; see docs/baking.md.
"""

from . import outputs, pngio
from .job import BakeJob, BakeResult, BakeSettings, bake_texture
from .outputs import read_exr
from .refine import Leaves, Refiner
from .sliced import BakeCancelled, SlicedJob
from .texels import Texels, auto_resolution, fill_margin, rasterize

__all__ = [
    "BakeCancelled", "BakeJob", "BakeResult", "BakeSettings", "Leaves", "Refiner", "SlicedJob",
    "Texels", "auto_resolution", "bake_texture", "fill_margin", "outputs", "pngio",
    "rasterize", "read_exr",
]
