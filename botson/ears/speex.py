"""Speex's echo canceller (libspeexdsp's MDF adaptive filter) through ctypes: a linear canceller.

It subtracts its estimate of the echo and nothing else, so a person talking over the robot
keeps their level (WebRTC's AEC3 also suppresses what its linear filter leaves, and ducks a
new voice for its first few hundred milliseconds). It removes less echo than AEC3. The
library is Debian's `libspeexdsp1` (scripts/setup.sh installs it; Raspberry Pi OS ships
the same package for arm64): no Python wheel is needed.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

import numpy as np

from botson.audio import SPEECH_RATE_HZ

LIBRARY_NAMES = ("libspeexdsp.so.1", "libspeexdsp.so")
FILTER_MS = 400
"""Echo the adaptive filter models: the room's delay plus its reverberant tail, milliseconds."""
SPEEX_ECHO_SET_SAMPLING_RATE = 24
SPEEX_FRAME_SAMPLES = SPEECH_RATE_HZ // 50
"""The filter steps in 20 ms frames (one mic frame of the ears)."""


@functools.cache
def speex_library() -> ctypes.CDLL | None:
    """libspeexdsp loaded with the echo canceller's signatures, or None when it is not installed."""
    names = [n for n in (ctypes.util.find_library("speexdsp"),) if n] + list(LIBRARY_NAMES)
    for name in names:
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        lib.speex_echo_state_init.restype = ctypes.c_void_p
        lib.speex_echo_state_init.argtypes = [ctypes.c_int, ctypes.c_int]
        lib.speex_echo_state_destroy.argtypes = [ctypes.c_void_p]
        lib.speex_echo_cancellation.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_int16)] * 3
        lib.speex_echo_ctl.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p]
        return lib
    return None


def speex_available() -> bool:
    """True when libspeexdsp can be loaded."""
    return speex_library() is not None


def _pointer(samples: np.ndarray) -> ctypes._Pointer[ctypes.c_int16]:
    """A ctypes pointer to a C-contiguous int16 array's data."""
    return samples.ctypes.data_as(ctypes.POINTER(ctypes.c_int16))


class SpeexEchoCanceller:
    """libspeexdsp's echo canceller at 16 kHz: each 20 ms mic frame with what played over the same time."""

    name = "speex"

    def __init__(self, filter_ms: int = FILTER_MS) -> None:
        lib = speex_library()
        if lib is None:
            raise RuntimeError("libspeexdsp is not installed (apt-get install libspeexdsp1)")
        self._lib = lib
        self._state = lib.speex_echo_state_init(SPEEX_FRAME_SAMPLES, filter_ms * SPEECH_RATE_HZ // 1000)
        rate = ctypes.c_int(SPEECH_RATE_HZ)
        lib.speex_echo_ctl(self._state, SPEEX_ECHO_SET_SAMPLING_RATE, ctypes.byref(rate))

    def process(self, mic: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """The mic with the filter's echo estimate taken out, 20 ms at a time (a shorter tail is padded)."""
        out = np.empty(len(mic), np.int16)
        for at in range(0, len(mic), SPEEX_FRAME_SAMPLES):
            near = _frame(mic[at : at + SPEEX_FRAME_SAMPLES])
            far = _frame(reference[at : at + SPEEX_FRAME_SAMPLES])
            cleaned = np.empty(SPEEX_FRAME_SAMPLES, np.int16)
            self._lib.speex_echo_cancellation(self._state, _pointer(near), _pointer(far), _pointer(cleaned))
            out[at : at + SPEEX_FRAME_SAMPLES] = cleaned[: len(out) - at]
        return out

    def __del__(self) -> None:
        state, self._state = getattr(self, "_state", None), None
        if state:
            self._lib.speex_echo_state_destroy(state)


def _frame(samples: np.ndarray) -> np.ndarray:
    """Exactly one speex frame of int16, contiguous (zero-padded)."""
    frame = np.zeros(SPEEX_FRAME_SAMPLES, np.int16)
    frame[: len(samples)] = samples
    return frame
