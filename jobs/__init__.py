"""Blender-side jobs: a texture bake or a light field of one object, validated against the
scene before any work, driven in time slices (`base.SlicedJob`) by the modal operator, the
command line and the tests alike."""
