"""A real core sampler whose bounds fail over part of the UV square: what a worker process
meets when evaluation raises (no bpy here, so worker processes can import it)."""

from __future__ import annotations

from affine_bake.shader_nodes.sampler import Sampler

FAILURE_TEXT = "deliberate failure over u >= 0.5"


class FailingSampler(Sampler):
    """Bounds of boxes reaching u >= 0.5 raise RuntimeError(FAILURE_TEXT) (in the bake, not
    in a jump probe before it: split_jumps is decided)."""

    split_jumps = False

    def bounds(self, uv_lo, uv_hi, method="aa", **kw):
        if (uv_hi[:, 0] > 0.5).any():
            raise RuntimeError(FAILURE_TEXT)
        return super().bounds(uv_lo, uv_hi, method, **kw)
