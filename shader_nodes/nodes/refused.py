"""Nodes that cannot be evaluated on the surface alone, refused up front with the reason:
they trace rays into the scene, loop over its lights, or exist only in EEVEE."""

from __future__ import annotations

from ..registry import refuse

refuse("Ambient Occlusion traces rays into the scene around each point; bake it with "
       "Cycles (Bake Type: Ambient Occlusion) and feed it in as an image",
       "ShaderNodeAmbientOcclusion")
refuse("Bevel traces rays to nearby surfaces to round the normal; bake it with Cycles "
       "(Bake Type: Normal) and use a Normal Map", "ShaderNodeBevel")
refuse("Raycast traces a ray into the scene", "ShaderNodeRaycast")
refuse("Script runs an OSL shader, which Affine Bake cannot evaluate", "ShaderNodeScript")
refuse("Shader to RGB is EEVEE-only: it turns a shader's lit result into a colour, which "
       "needs the scene's lights", "ShaderNodeShaderToRGB")
refuse("Specular BSDF is EEVEE-only: its result needs the scene's lights",
       "ShaderNodeEeveeSpecular")
refuse("Light Falloff scales by the length of the ray that reaches the point, which a "
       "texture bake does not have", "ShaderNodeLightFalloff")
refuse("Camera Data's View Vector, View Z Depth and View Distance need a camera, which a "
       "texture bake does not have", "ShaderNodeCameraData")
