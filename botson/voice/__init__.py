"""The voice: text to speech (piper, espeak-ng, OpenAI-compatible) and the speakers that play it."""
