"""New node materials, the same on every supported Blender (4.x starts a material without a
node tree)."""

from __future__ import annotations

import bpy


def new_node_material(name: str) -> tuple[bpy.types.Material, bpy.types.NodeTree,
                                          bpy.types.Node]:
    """A new material whose node tree holds only a Material Output: (material, tree, output)."""
    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    return mat, tree, tree.nodes.new("ShaderNodeOutputMaterial")
