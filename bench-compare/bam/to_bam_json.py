"""Convert Sinew's named-column XL330 logs (CSV, `# key = value` headers) to BAM's raw JSON
records, which `python -m bam.process` then resamples at a fixed dt for `bam.fit`."""
import csv
import json
import pathlib
import sys


def convert(src: pathlib.Path, dst_dir: pathlib.Path) -> None:
    header = {}
    lines = []
    for line in src.read_text().splitlines():
        if line.startswith("#"):
            body = line[1:]
            if "=" in body:
                key, value = body.split("=", 1)
                header[key.strip()] = value.split("#")[0].strip()
        elif line.strip():
            lines.append(line)
    rows = list(csv.DictReader(lines))
    entries = [
        {
            "timestamp": float(r["t"]),
            "goal_position": float(r["goal_position"]),
            "position": float(r["position"]),
            "speed": float(r["speed"]),
            "torque_enable": float(r["torque_enable"]),
        }
        for r in rows
    ]
    record = {
        "mass": float(header["mass"]),
        "arm_mass": 0.0,
        "length": float(header["length"]),
        "kp": int(float(header["kp"])),
        "vin": float(header["vin"]),
        "motor": header.get("motor", "xl330"),
        "trajectory": header.get("trajectory", src.stem),
        "entries": entries,
    }
    (dst_dir / (src.stem + ".json")).write_text(json.dumps(record))


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for f in sys.argv[2:]:
        convert(pathlib.Path(f), out)
