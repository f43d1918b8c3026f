"""The body firmware from Python: build it (arduino-mk), flash it (avrdude), run it in simavr.

`botson.firmware.sim.FirmwareSim` starts the real firmware in the simulator and
gives its pty; `botson.firmware.link.LineLink` is a small line exchange over
pyserial for tests and tools. The protocol is docs/protocol.md.
"""
