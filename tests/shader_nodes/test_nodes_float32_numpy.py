"""The float32 kernels give bit-identical results under numpy 1.26 and numpy 2.x.

numpy 2 (NEP 50) changed how float32 values combine with Python scalars and 0-d arrays
(numpy 1.26 promoted by value). The kernels that mimic Cycles' float32 arithmetic must not
depend on that: each is run on Python scalars, 0-d arrays and float32/float64 arrays, and
the bytes and dtypes of every result are hashed. The digest was recorded under numpy 2.5
(bpy 5.2) and is asserted under whichever numpy runs the test (1.26 in the 4.5 and 5.0
matrix venvs).
"""

from __future__ import annotations

import hashlib

import numpy as np

from affine_bake.shader_nodes.nodes import _voronoi_hash as pcg
from affine_bake.shader_nodes.nodes import brick, hash, perlin

DIGEST = "44d25c4d524b5e79f8dfe613001ac48fcc00e77c95b87e40541f4520e20766fd"


def _inputs():
    xs = [0.25, -3.75, 1e6 + 0.5, 12345.678]
    yield from xs  # Python floats
    yield from (np.float64(x) for x in xs)  # numpy float64 scalars
    yield from (np.float32(x) for x in xs)  # numpy float32 scalars
    yield np.array(xs, dtype=np.float32)
    yield np.array(xs, dtype=np.float64)
    yield np.linspace(-7.3, 9.1, 257, dtype=np.float32)


def _results():
    for x in _inputs():
        y = x * 0.5  # float32 scalar x Python float: promoted differently by numpy 1 and 2
        yield perlin.snoise_point([np.asarray(x)])
        yield perlin.snoise_point([np.asarray(x), np.asarray(y)])
        yield perlin.snoise_point([np.asarray(x), np.asarray(y), np.asarray(x) - 1.5])
        yield perlin.snoise_point([np.asarray(x), np.asarray(y), np.asarray(x) - 1.5,
                                   np.asarray(y) + 2.25])
        yield hash.hash_float_to_float(x)
        yield hash.hash_float2_to_float(x, y)
        yield hash.hash_float3_to_float(x, y, x)
        yield hash.hash_float4_to_float(x, y, x, y)
        cell = np.floor(np.asarray(x))
        yield from pcg.hash_int2_to_float2(cell, cell + 1)
        yield from pcg.hash_int3_to_float3(cell, cell - 1, cell + 2)
        yield from pcg.hash_int4_to_float4(cell, cell - 1, cell + 2, cell * 3)
        yield brick.brick_noise((np.asarray(np.abs(cell), dtype=np.int64) & 0xFFFFFFFF)
                                .astype(np.uint32))


def digest() -> str:
    h = hashlib.sha256()
    for r in _results():
        a = np.asarray(r)
        h.update(a.dtype.str.encode())
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def test_float32_kernels_bit_identical_across_numpy_versions():
    assert digest() == DIGEST, f"numpy {np.__version__}"


# recorded under numpy 2.x (bpy 5.2)
GABOR_DIGEST = "44a3bb12c85ac6f3f490a634e94391b3c2e102ed7586257825afb9f5f192ed44"


def gabor_digest() -> str:
    """The Gabor point kernel (2D and 3D) on Python-float and float32/float64-array inputs."""
    from affine_bake.shader_nodes.nodes import gabor

    h = hashlib.sha256()
    xs = np.linspace(-7.3, 9.1, 97)
    for dtype in (np.float32, np.float64):
        vector = (xs.astype(dtype), (xs * 0.5).astype(dtype), (1.25 - xs).astype(dtype))
        for dims, orientation in ((2, {"Orientation 2D": 0.7}),
                                  (3, {"Orientation 3D": (0.3, -0.6, 0.2)})):
            for anisotropy in (1.0, 0.35):
                inp = {"Vector": vector, "Scale": 1.7, "Frequency": 2.5,
                       "Anisotropy": anisotropy, **orientation}
                for value in gabor._point_outputs(inp, dims, xs.size, np.float64).values():
                    h.update(np.ascontiguousarray(value).tobytes())
    return h.hexdigest()


def test_gabor_point_kernel_bit_identical_across_numpy_versions():
    assert gabor_digest() == GABOR_DIGEST, f"numpy {np.__version__}"
