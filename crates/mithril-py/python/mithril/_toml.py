"""A dict of parameter sections as TOML text (Python reads TOML, `tomllib`, but does not write
it). Tables nest; values are booleans, integers, floats (written to round-trip exactly, inf and
nan included), strings and lists of them."""

from __future__ import annotations

import json
import math
from typing import Any, Mapping


def _value(v: Any, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, key) for x in v) + "]"
    if hasattr(v, "tolist"):
        return _value(v.tolist(), key)
    raise TypeError(f"{key}: cannot write a {type(v).__name__} as a parameter value")


def dumps(d: Mapping[str, Any]) -> str:
    lines: list[str] = []

    def table(t: Mapping[str, Any], prefix: str) -> None:
        scalars = [(k, v) for k, v in t.items() if not isinstance(v, Mapping)]
        tables = [(k, v) for k, v in t.items() if isinstance(v, Mapping)]
        if prefix and (scalars or not tables):
            lines.append(f"[{prefix}]")
        for k, v in scalars:
            lines.append(f"{json.dumps(str(k))} = {_value(v, f'{prefix}.{k}' if prefix else k)}")
        if prefix and scalars:
            lines.append("")
        for k, v in tables:
            name = json.dumps(str(k))
            table(v, f"{prefix}.{name}" if prefix else name)

    table(d, "")
    return "\n".join(lines) + "\n"
