"""The conversation: a Robot's reply path, and turn-taking strategies over the same organs and events.

- robot.py: the organs on one bus, warm-up, conversations, the reply (think, speak, gesture)
- reply.py / voice_out.py: one reply's way out to the bus, the body and the speaker
- speculation.py: a reply started during the end silence, shown once the end is confirmed
- turns/: how turns are taken (half_duplex.py: the paper's; others beside it)
- build.py: a Robot from config
"""

from botson.conversation.build import build_robot
from botson.conversation.reply import GESTURE_WAIT_S
from botson.conversation.result import TurnResult
from botson.conversation.robot import Ears, Robot

__all__ = ["GESTURE_WAIT_S", "Ears", "Robot", "TurnResult", "build_robot"]
