"""An LCM log of lqdg flights as an MCAP file (PyPI mcap) that Foxglove Studio and PlotJuggler
open: one MCAP channel per LCM channel, message encoding "json", schema encoding "jsonschema"
(the JSON Schema of the channel's LCM type, derived from the generated Python class), log_time
and publish_time the recorder's receive time (ns). Neither viewer reads LCM logs themselves.
"""
from __future__ import annotations

import collections
import dataclasses
import json
import math

from mcap.writer import CompressionType, Writer

from .reader import decoders, iter_events


def _schema_of(value) -> dict:
    if isinstance(value, bool):
        return {"type": "boolean"}
    if isinstance(value, int):
        return {"type": "integer"}
    if isinstance(value, float):
        return {"type": "number"}
    if isinstance(value, (str, bytes)):
        return {"type": "string"}
    if isinstance(value, (list, tuple)):
        items = _schema_of(value[0]) if value else {}
        return {"type": "array", "items": items, "minItems": len(value), "maxItems": len(value)}
    raise TypeError(f"no JSON Schema for {type(value).__name__}")


def json_schema(cls) -> dict:
    """The JSON Schema of an lcm-gen Python message class: its fields (__slots__) with the
    types of a default-constructed message's values (lcm-gen sets every field: 0, 0.0, "",
    fixed-length lists)."""
    zero = cls()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": f"{cls.__module__.split('.')[0]}.{cls.__name__}",
            "type": "object",
            "properties": {k: _schema_of(getattr(zero, k)) for k in cls.__slots__},
            "required": list(cls.__slots__)}


def _plain(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None  # JSON has no NaN/inf; the schema's number then reads as null
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def message_json(m) -> bytes:
    return json.dumps({k: _plain(getattr(m, k)) for k in m.__slots__},
                      separators=(",", ":"), allow_nan=False).encode()


@dataclasses.dataclass
class Written:
    written: collections.Counter
    undecodable: collections.Counter
    unknown: collections.Counter


def write(log_path: str, out_path: str, types, prefix: str = "LQDG_") -> Written:
    dec = decoders(types, prefix)
    n = Written(collections.Counter(), collections.Counter(), collections.Counter())
    channels = {}  # LCM channel -> MCAP channel id
    with open(out_path, "wb") as stream:
        w = Writer(stream, compression=CompressionType.ZSTD)
        w.start(profile="", library="lqdg-log")
        for ts, channel, data in iter_events(log_path):
            cls = dec.get(channel)
            if cls is None:
                n.unknown[channel] += 1
                continue
            try:
                m = cls.decode(data)
            except ValueError:
                n.undecodable[channel] += 1
                continue
            if channel not in channels:
                schema = w.register_schema(name=json_schema(cls)["title"], encoding="jsonschema",
                                           data=json.dumps(json_schema(cls)).encode())
                channels[channel] = w.register_channel(topic=channel, message_encoding="json",
                                                       schema_id=schema)
            t_ns = int(ts) * 1000
            w.add_message(channels[channel], log_time=t_ns, publish_time=t_ns,
                          data=message_json(m), sequence=n.written[channel])
            n.written[channel] += 1
        w.finish()
    return n
