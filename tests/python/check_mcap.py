#!/usr/bin/env python3
"""Reads a grainspread MCAP log with the reference Python readers (mcap + protobuf decoding)
and checks it against what the simulation recorded.

usage: check_mcap.py RUN.mcap EXPECTED.json
EXPECTED.json: {"counts": {topic: n}, "frames": [{"index": k, "t": t, "positions": [[x,y,z],...],
"radii": [...], "velocities": [...]}, ...], "n_grains": N}
Exits 0 when everything matches, 1 with a message otherwise.
"""
import json
import struct
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


def main():
    path, expected_path = sys.argv[1], sys.argv[2]
    expected = json.load(open(expected_path))
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = {}
        for ch_id, n in summary.statistics.channel_message_counts.items():
            counts[summary.channels[ch_id].topic] = n
        if counts != expected["counts"]:
            sys.exit(f"channel counts {counts} != expected {expected['counts']}")
        schemas = {summary.channels[c].topic: summary.schemas[summary.channels[c].schema_id].name for c in summary.channels}
        want = {"/grains": "foxglove.PointCloud", "/scene": "foxglove.SceneUpdate", "/plate": "foxglove.PoseInFrame",
                "/metrics": "grainspread.Metrics"}
        if schemas != want:
            sys.exit(f"schemas {schemas} != {want}")
        meta = list(reader.iter_metadata())
        if not meta or "scenario_ron" not in meta[0].metadata:
            sys.exit("no scenario metadata")
        attachments = [a.name for a in reader.iter_attachments()]
        if "scenario.ron" not in attachments:
            sys.exit(f"no scenario.ron attachment: {attachments}")
        clouds = [proto for _, _, _, proto in reader.iter_decoded_messages(topics=["/grains"])]
        for fr in expected["frames"]:
            pc = clouds[fr["index"]]
            names = [fl.name for fl in pc.fields]
            if names != ["x", "y", "z", "radius", "vx", "vy", "vz", "wx", "wy", "wz"] or pc.point_stride != 40:
                sys.exit(f"fields {names} stride {pc.point_stride}")
            n = len(pc.data) // 40
            if n != expected["n_grains"]:
                sys.exit(f"frame {fr['index']}: {n} points, expected {expected['n_grains']}")
            t = pc.timestamp.seconds + pc.timestamp.nanos * 1e-9
            if abs(t - fr["t"]) > 1e-6:
                sys.exit(f"frame {fr['index']}: t = {t}, expected {fr['t']}")
            for i in range(n):
                rec = struct.unpack_from("<10f", pc.data, 40 * i)
                want = [f32(v) for v in fr["positions"][i] + [fr["radii"][i]] + fr["velocities"][i] + fr["spins"][i]]
                if list(rec) != want:
                    sys.exit(f"frame {fr['index']} grain {i}: {rec} != {want}")
        metrics = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/metrics"])]
        if not all({"t", "H", "W", "ke_per_grain"} <= set(m) for m in metrics):
            sys.exit("metrics lack fields")
    print(f"python mcap check ok: {counts}")


if __name__ == "__main__":
    main()
