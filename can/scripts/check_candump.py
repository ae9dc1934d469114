#!/usr/bin/env python3
"""Decodes a Sinew candump log with cantools and the shipped DBC file, and checks every signal
against the values that were sent (one JSON line per frame, written by the record_candump
example). f32 signals must agree to 2^-23 relative, the others to 1e-9."""
import json
import sys

import cantools
from cantools.logreader import Parser


def main(dbc_path, log_path, expected_path):
    db = cantools.database.load_file(dbc_path)
    with open(log_path) as log:
        frames = list(Parser(log))
    with open(expected_path) as f:
        expected = [json.loads(line) for line in f]
    assert frames, "the log is empty"
    assert len(frames) == len(expected), f"{len(frames)} frames, {len(expected)} expected"
    checked = 0
    kinds = set()
    for frame, want in zip(frames, expected):
        assert frame.frame_id == want["id"], (frame.frame_id, want["id"])
        message = db.get_message_by_frame_id(frame.frame_id)
        assert message.is_fd, f"{message.name} is not a CAN FD message in the DBC"
        got = message.decode(frame.data, decode_choices=False, scaling=True)
        assert set(got) == set(want["signals"]), (message.name, set(got) ^ set(want["signals"]))
        for name, value in want["signals"].items():
            is_float = message.get_signal_by_name(name).is_float
            tolerance = 2.0**-23 * abs(value) if is_float else 1e-9 * max(1.0, abs(value))
            assert abs(got[name] - value) <= tolerance, f"{message.name}.{name}: cantools {got[name]}, sent {value}"
            checked += 1
        kinds.add(message.name.split("_")[0])
    for kind in ("Control", "Sync", "Knot", "State", "Heartbeat"):
        assert kind in kinds, f"no {kind} frame in the log"
    print(f"cantools decoded {len(frames)} frames ({', '.join(sorted(kinds))}), {checked} signal values as sent")


if __name__ == "__main__":
    main(*sys.argv[1:4])
