"""The trigger organ: what starts a conversation (the paper's push-button)."""

from botson.trigger.triggers import GpioButtonTrigger, KeyboardTrigger, PressTrigger, make_trigger

__all__ = ["GpioButtonTrigger", "KeyboardTrigger", "PressTrigger", "make_trigger"]
