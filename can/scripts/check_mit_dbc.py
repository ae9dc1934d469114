#!/usr/bin/env python3
"""Decodes MIT frames with cantools and can/mit_ak80-9.dbc and checks every signal against the
value Sinew's decoder read (one JSON line per frame, written by the record_mit_frames example).
Sinew decodes in single precision, cantools in double: they must agree to 1e-6 of the range."""
import json
import sys

import cantools


def main(dbc_path, frames_path):
    db = cantools.database.load_file(dbc_path)
    with open(frames_path) as f:
        frames = [json.loads(line) for line in f]
    assert frames, "no frames"
    checked = 0
    for frame in frames:
        message = db.get_message_by_frame_id(frame["id"])
        assert not message.is_fd, f"{message.name} must be a classic CAN message"
        got = message.decode(bytes.fromhex(frame["data"]), decode_choices=False, scaling=True)
        assert set(got) == set(frame["signals"]), (message.name, set(got) ^ set(frame["signals"]))
        for name, value in frame["signals"].items():
            signal = message.get_signal_by_name(name)
            span = max(1.0, signal.maximum - signal.minimum)
            assert abs(got[name] - value) <= 1e-6 * span, f"{message.name}.{name}: cantools {got[name]}, Sinew {value} ({frame['data']})"
            checked += 1
    print(f"cantools decoded {len(frames)} MIT frames, {checked} signal values as Sinew reads them")


if __name__ == "__main__":
    main(*sys.argv[1:3])
