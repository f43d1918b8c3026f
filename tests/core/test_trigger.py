"""Triggers: the fake press trigger, and the GPIO button on gpiozero's mock pins."""

import asyncio

import pytest

from botson.config import TriggerConfig
from botson.errors import ConfigError
from botson.trigger import GpioButtonTrigger, PressTrigger, make_trigger


async def test_press_then_close():
    trigger = PressTrigger()
    trigger.press()
    assert await asyncio.wait_for(trigger.wait(), 1)
    trigger.close()
    assert await asyncio.wait_for(trigger.wait(), 1) is False


async def test_press_from_another_thread():
    trigger = PressTrigger()
    waiting = asyncio.create_task(trigger.wait())
    await asyncio.sleep(0.01)
    await asyncio.to_thread(trigger.press)
    assert await asyncio.wait_for(waiting, 1)


@pytest.fixture
def mock_pins():
    from gpiozero import Device
    from gpiozero.pins.mock import MockFactory

    Device.pin_factory = MockFactory()
    yield Device.pin_factory
    Device.pin_factory.reset()
    Device.pin_factory = None


async def test_gpio_button_press_starts_a_conversation(mock_pins):
    trigger = GpioButtonTrigger(pin=17, bounce_ms=0)
    waiting = asyncio.create_task(trigger.wait())
    await asyncio.sleep(0.01)
    pin = mock_pins.pin(17)
    await asyncio.to_thread(pin.drive_low)  # button pressed: pin pulled to ground
    assert await asyncio.wait_for(waiting, 2)
    trigger.close()


def test_always_trigger_is_pressed_once():
    trigger = make_trigger(TriggerConfig(kind="always"))

    async def two_waits():
        first = await trigger.wait()
        trigger.close()
        return first, await trigger.wait()

    assert asyncio.run(two_waits()) == (True, False)


def test_unknown_trigger_kind():
    with pytest.raises(ConfigError, match="allowed values are keyboard, gpio, web, always"):
        make_trigger(TriggerConfig(kind="foot-pedal"))  # type: ignore[arg-type]
