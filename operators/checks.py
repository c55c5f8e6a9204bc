"""Why an operator cannot run on the current context, as a message for poll() and reports."""

from __future__ import annotations


def why_not_bakeable(obj) -> str | None:
    """None when `obj` can be baked, else the reason in words a user can act on."""
    if obj is None:
        return "Select a mesh object to bake"
    if obj.type != "MESH":
        return f'"{obj.name}" is a {obj.type.lower()}, not a mesh: select a mesh object'
    if not obj.data.uv_layers:
        return f'Mesh "{obj.name}" has no UV map: unwrap it first (UV > Unwrap)'
    if not any(slot.material for slot in obj.material_slots):
        return f'Object "{obj.name}" has no material: add one with procedural nodes'
    return None


class PollReason:
    """Mixin for an operator whose poll() is `poll_reason(context)`: None when it can run,
    else the words Blender shows on the greyed-out button (a subclass adds its own reasons
    after super().poll_reason's)."""

    @classmethod
    def poll_reason(cls, context) -> str | None:
        return why_not_bakeable(context.active_object)

    @classmethod
    def poll(cls, context) -> bool:
        reason = cls.poll_reason(context)
        if reason:
            cls.poll_message_set(reason)
        return reason is None
