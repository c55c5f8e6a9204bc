"""Blender glue that is not an operator: the scene settings, the EEVEE previews, renders,
image datablocks and the demo scene."""
