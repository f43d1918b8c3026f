"""What hardware this machine has: audio devices and serial ports, for `run` and `doctor`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class AudioDevice:
    """One sounddevice device."""

    index: int
    name: str
    inputs: int
    outputs: int
    default_rate_hz: float


def audio_devices() -> tuple[list[AudioDevice], str]:
    """All audio devices, and '' or the reason none can be listed (PortAudio missing...)."""
    try:
        import sounddevice as sd

        found = sd.query_devices()
    except (OSError, ImportError) as exc:
        return [], f"PortAudio not usable ({exc}); install it: sudo apt-get install libportaudio2"
    except Exception as exc:  # noqa: BLE001 - sounddevice raises PortAudioError
        return [], f"cannot list audio devices ({exc})"
    rows: list[Any] = list(found) if isinstance(found, list | tuple) else list(found)  # DeviceList
    return [AudioDevice(i, d["name"], d["max_input_channels"], d["max_output_channels"],
                        d["default_samplerate"]) for i, d in enumerate(rows)], ""


def find_audio_device(spec: str, direction: str) -> AudioDevice | None:
    """The device named or numbered by spec ('default' = first with channels) that can record/play."""
    devices, _ = audio_devices()
    usable = [d for d in devices if (d.inputs if direction == "input" else d.outputs) > 0]
    if spec in ("", "default"):
        return _default_device(usable, direction)
    if spec.isdigit():
        return next((d for d in usable if d.index == int(spec)), None)
    return next((d for d in usable if spec.lower() in d.name.lower()), None)


def _default_device(usable: list[AudioDevice], direction: str) -> AudioDevice | None:
    """PortAudio's default device for the direction, else the first usable one."""
    try:
        import sounddevice as sd

        default = sd.default.device[0 if direction == "input" else 1]
    except Exception:  # noqa: BLE001
        default = -1
    return next((d for d in usable if d.index == default), usable[0] if usable else None)


def serial_ports() -> list[tuple[str, str]]:
    """Serial ports as (device, description with USB id)."""
    from serial.tools import list_ports

    return [(p.device, f"{p.description} [{p.vid:04x}:{p.pid:04x}]" if p.vid else p.description)
            for p in list_ports.comports()]
