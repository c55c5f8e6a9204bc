"""The lights and World of a bpy scene as the plain `lightfield.shading.Lighting` the
light-field shading evaluates (what is not modelled is said in a LightFieldWarning)."""

from __future__ import annotations

import warnings
from typing import Any

import mathutils
import numpy as np

from ..lightfield.shading import Light, LightFieldWarning, Lighting


def _vec(v) -> tuple:
    return tuple(float(x) for x in v)


def lighting_from_scene(scene: Any) -> Lighting:
    """Lights (render-visible light objects) and the World colour of a bpy scene."""
    lights = []
    for ob in scene.objects:
        if ob.type != "LIGHT" or ob.hide_render:
            continue
        d = ob.data
        m = ob.matrix_world
        z = m.to_3x3() @ mathutils.Vector((0.0, 0.0, 1.0))
        z = np.asarray(z, dtype=np.float64)
        z /= np.linalg.norm(z)
        common = dict(color=_vec(d.color), energy=float(d.energy),
                      position=_vec(m.translation), name=ob.name)
        if d.type == "SUN":
            if d.angle > 0:
                warnings.warn(LightFieldWarning(f"Sun {ob.name!r} has angle {d.angle:.4g}: "
                                                "treated as a sharp (angle 0) sun"), stacklevel=2)
            lights.append(Light("SUN", direction=_vec(z), **common))
        elif d.type in ("POINT", "SPOT"):
            if getattr(d, "shadow_soft_size", 0.0) > 0:
                warnings.warn(LightFieldWarning(f"{d.type.title()} {ob.name!r} has radius "
                                                f"{d.shadow_soft_size:.4g}: treated as a point"),
                              stacklevel=2)
            extra = {}
            if d.type == "SPOT":
                extra = dict(spot_size=float(d.spot_size), spot_blend=float(d.spot_blend))
            lights.append(Light(d.type, axis=_vec(-z), **common, **extra))
        elif d.type == "AREA":
            warnings.warn(LightFieldWarning(f"Area light {ob.name!r} is treated as a point at "
                                            "its centre with a cosine falloff"), stacklevel=2)
            lights.append(Light("AREA", axis=_vec(-z), **common))
    return Lighting(lights, world_color(scene))


def world_color(scene: Any) -> tuple:
    """The World's constant radiance: an unlinked Background colour × strength feeding the
    world output, else `world.color`; black without a world."""
    world = scene.world
    if world is None:
        return (0.0, 0.0, 0.0)
    tree = getattr(world, "node_tree", None)
    if tree is not None:
        for node in tree.nodes:
            if node.bl_idname == "ShaderNodeBackground" and node.outputs[0].is_linked:
                col, strength = node.inputs["Color"], node.inputs["Strength"]
                if col.is_linked or strength.is_linked:
                    warnings.warn(LightFieldWarning("the World background is textured: its "
                                                    "default colour is used as ambient"),
                                  stacklevel=2)
                s = float(strength.default_value)
                return tuple(float(c) * s for c in list(col.default_value)[:3])
    return _vec(world.color)
