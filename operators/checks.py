"""Why an operator cannot run on the current context, as a message for poll() and reports."""

from __future__ import annotations

from ..jobs.scene import why_not_bakeable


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


class NeedsLastBake(PollReason):
    """PollReason that also needs the last texture bake's figures on the scene."""

    nothing_text = "Bake first: there is no baked texture"

    @classmethod
    def poll_reason(cls, context) -> str | None:
        reason = super().poll_reason(context)
        if reason:
            return reason
        return None if context.scene.affine_bake.last_stats else cls.nothing_text
