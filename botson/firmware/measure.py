"""Measure the firmware in simavr: flash/RAM use, STATUS round trip over the pty, gesture timing.

    python -m botson.firmware.measure [--exchanges 200] [--seeds 3]

Gesture timing compares each play's measured duration with its table's: the
planned duration (`OK play ... ms=`, the table scaled by the seed's timing)
and the nominal one (the table at 100 %, fewest cycles). Durations are measured in simulated
time from the pulses (first to last frame away from rest) and in wall time
from OK to DONE.
"""

from __future__ import annotations

import argparse
import statistics
import time

from botson.firmware.build import FLASH_BYTES, RAM_BYTES, build_firmware
from botson.firmware.gestures_h import built_in_gestures, nominal_ms
from botson.firmware.link import LineLink
from botson.firmware.sim import FirmwareSim, PulseFrame

REST_US = 1500.0
MOVED_US = 3.0
FRAME_MS = 20.0


def percentile(values: list[float], share: float) -> float:
    """The value below which `share` of the sorted values fall (nearest rank)."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(share * len(ordered)))]


def round_trips_ms(link: LineLink, count: int) -> list[float]:
    """Wall time of `count` STATUS exchanges, milliseconds each."""
    times = []
    for _ in range(count):
        start = time.perf_counter()
        link.command("STATUS")
        times.append((time.perf_counter() - start) * 1000)
    return times


def moving_span_ms(frames: list[PulseFrame]) -> float:
    """Simulated time from the first to the end of the last frame with a joint away from rest."""
    moving = [f.t_ms for f in frames if any(w is not None and abs(w - REST_US) > MOVED_US for w in f.us)]
    return moving[-1] - moving[0] + FRAME_MS if moving else 0.0


def time_gesture(sim: FirmwareSim, link: LineLink, name: str, seed: int) -> tuple[int, float, float]:
    """(planned_ms, simulated_ms, wall_ms) of one play."""
    before = len(sim.pulses())
    start = time.monotonic()
    ok = link.command(f"PLAY {name} {seed}")
    planned_ms = int(ok.split("ms=")[1])
    link.wait_for(f"DONE {name}", 30.0)
    wall_ms = (time.monotonic() - start) * 1000
    time.sleep(0.1)
    return planned_ms, moving_span_ms(sim.pulses()[before:]), wall_ms


def main(argv: list[str] | None = None) -> int:
    """Print the measurements."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exchanges", type=int, default=200)
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args(argv)
    image = build_firmware()
    print(f"flash {image.flash_bytes} B ({100 * image.flash_bytes / FLASH_BYTES:.1f}%), "
          f"static RAM {image.ram_bytes} B ({100 * image.ram_bytes / RAM_BYTES:.1f}%)")
    with FirmwareSim() as sim:
        link = LineLink(sim.port)
        link.wait_banner(15.0)
        rtt = round_trips_ms(link, args.exchanges)
        print(f"STATUS round trip over {args.exchanges}: median {statistics.median(rtt):.1f} ms, "
              f"p95 {percentile(rtt, 0.95):.1f} ms, max {max(rtt):.1f} ms")
        print("gesture   seed  nominal planned  sim(ms) sim/planned  wall(ms)")
        for gesture in built_in_gestures():
            name, nominal = gesture.name, nominal_ms(gesture.table)
            for seed in range(1, args.seeds + 1):
                planned, sim_ms, wall = time_gesture(sim, link, name, seed * 101)
                print(f"{name:9} {seed * 101:5} {nominal:7} {planned:7} {sim_ms:8.0f} {sim_ms / planned:11.3f} {wall:9.0f}")
        link.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
