"""Shader node graphs, bpy-free except `translate`: the IR (`ir`), node functions by type
(`registry`, `nodes/`), value conversion (`values`), the compiler and evaluator (`program`),
tape simplification (`tape`), the mesh domain (`mesh`), the `Sampler` (`sampler`) and the
errors a bad bake input raises (`errors`). The public entry point is `affine_bake.api`."""
