"""Numbers in input files, read as people write them.

Python's ``float`` accepts ``1_0`` (10), ``inf`` and ``nan``; YAML 1.1 reads ``5e-2`` as
text and ``010`` as 8. Input files take plain decimal numbers only: an optional sign,
digits with an optional decimal point, an optional exponent (``310.25``, ``-5``,
``.5``, ``5e-2``, ``1.5E+3``).
"""

from __future__ import annotations

import math
import re

#: A plain decimal number (the whole text must match).
PLAIN_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def parse_decimal(text: str) -> float:
    """The value of a plain decimal number.

    Raises:
        ValueError: ``text`` is not a plain decimal number, or not finite (``nan``,
            ``inf``, ``1e999``).
    """
    stripped = text.strip()
    if stripped.lower().lstrip("+-") in ("nan", "inf", "infinity"):
        raise ValueError(f"{text!r} is not finite")
    if not PLAIN_NUMBER.fullmatch(stripped):
        raise ValueError(f"{text!r} is not a number (write e.g. 0.125, -5 or 5e-2)")
    value = float(stripped)
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not finite")
    return value
