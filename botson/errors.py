"""User-facing errors: each prints as one line that names the thing and the fix."""


class BotsonError(Exception):
    """An error the CLI prints as one line and exits non-zero on, with no traceback."""

    exit_code = 2


class ConfigError(BotsonError):
    """A config key or value is wrong; the message names the key and the allowed values."""


class ModelMissingError(BotsonError):
    """A bundled model package is not installed."""


class DeviceError(BotsonError):
    """An audio device, serial port or GPIO pin is missing or refuses us."""


class AudioFormatError(BotsonError):
    """A WAV file is unreadable, empty or not audio."""


class OutputPathError(BotsonError):
    """A file or folder Botson was asked to write can't be written."""
