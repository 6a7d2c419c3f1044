"""JSON of untrusted text (model metadata, the studio's session index)."""

from __future__ import annotations

import json

from .limits import MAX_JSON_DEPTH


def parse_json(text: str, source: str):
    """``json.loads`` of untrusted text, refusing nesting deeper than :data:`MAX_JSON_DEPTH`.

    Raises
    ------
    ValueError
        If ``text`` is not JSON or nests too deep (before the parser would recurse).
    """
    depth = deepest = 0
    in_string = escaped = False
    for char in text:  # brackets outside strings; the parse below checks the rest
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    if deepest > MAX_JSON_DEPTH:
        raise ValueError(f"{source} nests {deepest} levels deep; at most {MAX_JSON_DEPTH} are "
                         "allowed")
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{source} is not valid JSON: {exc}") from None
