"""Each case's random seeds, derived from the campaign's seed and the case's values.

``case_seed(seed, values, stream)`` is the first 63 bits of the SHA-256 of the canonical JSON
``[seed, stream, [[path, value], ...]]`` (paths sorted, values in SI as in the summary, floats
written with Python's shortest round-trip repr). So:

* the same case gets the same seeds on every run, on any worker, after any rescheduling
  (nothing depends on the order cases run in, the process or the machine);
* ``"1 m"`` and ``"100 cm"`` are the same case, and give the same seeds;
* different streams (``"ship_motion.seed"``, ``"sensor.seed"``) are independent draws.

In a search the searched axis is left out of ``values``: every run of one bisection sees the
same wave realisation, scaled, so the criterion is a function of the searched value alone.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

__all__ = ["case_seed"]


def case_seed(seed: int, values: Mapping[str, Any], stream: str) -> int:
    """A seed in ``[0, 2**63)`` for ``stream`` of the case with ``values`` (see the module)."""
    canonical = json.dumps(
        [int(seed), stream, sorted([str(k), v] for k, v in values.items())],
        separators=(",", ":"),
        allow_nan=False,
    )
    digest = hashlib.sha256(canonical.encode("utf-8")).digest()
    return int.from_bytes(digest[:8], "big") >> 1
