"""What hardware this machine has: audio devices and serial ports, for `run` and `doctor`;
finding an audio device by name or index, for the mic (ears) and the speaker (voice)."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any

from botson.errors import DeviceError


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


def sounddevice_backend(backend: Any = None) -> Any:
    """The sounddevice module, or the stand-in given (see ears.fake_sounddevice)."""
    if backend is not None:
        return backend
    import sounddevice

    return sounddevice


def list_input_devices(backend: Any = None) -> list[dict[str, Any]]:
    """Input devices sounddevice can see: index, name, channels, default rate."""
    sd = sounddevice_backend(backend)
    found = []
    for index, dev in enumerate(sd.query_devices()):
        if dev["max_input_channels"] > 0:
            found.append({"index": index, "name": dev["name"], "channels": dev["max_input_channels"],
                          "default_rate_hz": int(dev["default_samplerate"])})
    return found


def rescan_devices(sd: Any) -> None:
    """Make PortAudio list the devices again (it lists them once, at start, so a replugged mic stays unseen).

    Only between streams: re-initialising PortAudio ends every open stream. The fake backend's
    list is always current (it has no _terminate)."""
    terminate, initialize = getattr(sd, "_terminate", None), getattr(sd, "_initialize", None)
    if terminate is None or initialize is None:
        return
    with contextlib.suppress(Exception):
        terminate()
        initialize()


def resolve_device(device: str | int | None, kind: str, backend: Any = None) -> int | None:
    """A sounddevice index from 'default', an index or a (part of a) name; DeviceError names what exists."""
    sd = sounddevice_backend(backend)

    if device in (None, "", "default"):
        try:
            sd.query_devices(kind=kind)
        except (sd.PortAudioError, ValueError):
            raise DeviceError(f"no default {kind} audio device: {_device_hint(sd, kind)}") from None
        return None
    devices = list(sd.query_devices())
    channels_key = "max_input_channels" if kind == "input" else "max_output_channels"
    text = str(device).strip()
    if text.isdigit():
        index = int(text)
        if index < len(devices) and devices[index][channels_key] > 0:
            return index
    else:
        for index, dev in enumerate(devices):
            if text.lower() in dev["name"].lower() and dev[channels_key] > 0:
                return index
    raise DeviceError(f"{kind} device {device!r} not found: {_device_hint(sd, kind)}")


def _device_hint(sd: Any, kind: str) -> str:
    """The list of devices of a kind, for error messages."""
    fix = "use --wav FILE" if kind == "input" else "use --out FILE.wav"
    key = "max_input_channels" if kind == "input" else "max_output_channels"
    names = [f"{i}: {d['name']}" for i, d in enumerate(sd.query_devices()) if d[key] > 0]
    return f"available are {'; '.join(names)}" if names else f"this machine has none (set it in botson.toml or {fix})"


def pick_rate(device: int | None, kind: str, wanted_hz: int, backend: Any = None) -> int:
    """wanted_hz if the device takes it, else its default rate (we resample); DeviceError if neither works."""
    sd = sounddevice_backend(backend)

    check = sd.check_input_settings if kind == "input" else sd.check_output_settings
    info = sd.query_devices(device, kind=kind)
    for rate in (wanted_hz, int(info["default_samplerate"]), 48000, 44100):
        try:
            check(device=device, samplerate=rate, channels=1, dtype="int16")
            return rate
        except (sd.PortAudioError, ValueError):
            continue
    raise DeviceError(f"{kind} device {info['name']!r} refuses {wanted_hz}, 48000 and 44100 Hz mono")
