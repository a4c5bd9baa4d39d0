#!/usr/bin/env python3
"""Reads an MCAP log that may be cut short (a killed run's <name>.mcap.partial) with the reference
Python reader, record by record, and prints what it could read as JSON:
{"messages": {topic: n}, "last_log_time": ns, "complete": bool, "stopped": "why" or null}

usage: read_partial.py FILE.mcap[.partial]
"""
import json
import sys

from mcap.records import Channel, Footer, Message
from mcap.stream_reader import StreamReader


def main():
    counts, topics, last, stopped, complete = {}, {}, 0, None, False
    with open(sys.argv[1], "rb") as f:
        try:
            for rec in StreamReader(f).records:
                if isinstance(rec, Channel):
                    topics[rec.id] = rec.topic
                elif isinstance(rec, Message):
                    t = topics.get(rec.channel_id, str(rec.channel_id))
                    counts[t] = counts.get(t, 0) + 1
                    last = max(last, rec.log_time)
                elif isinstance(rec, Footer):
                    complete = True
        except Exception as e:  # a cut-short file ends in the middle of a record
            stopped = f"{type(e).__name__}: {e}"
    print(json.dumps({"messages": counts, "last_log_time": last, "complete": complete, "stopped": stopped}))


if __name__ == "__main__":
    main()
