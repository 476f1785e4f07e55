"""The compiled entry point of a numba kernel: a call that skips the dispatcher's typing.

numba's dispatcher types every argument of every call (about 50 ns an argument, more for a
named tuple) to pick the compiled version, then unboxes them; the compiled version's own
entry point only unboxes, by the types it was compiled for, checking nothing but the arrays'
item sizes. So a hot loop that calls one kernel many times on arguments of the same types
(the compiled loop's interval on the same bundles, the controller's knots of a block on the
same buffers) calls it once through the dispatcher, which types the arguments (and compiles
or loads the version if need be), then through :func:`entry_point`. Measured: the compiled
loop's interval 75 us through the dispatcher on its named bundles, 22 us through the entry
point; the adaptive robust controller's knot (fifteen arrays) about 3 us less a call.
"""

from __future__ import annotations

from typing import Any

__all__ = ["entry_point"]


def entry_point(kernel: Any) -> Any:
    """The compiled entry point of ``kernel`` when it was compiled for exactly one signature
    (the one the dispatcher just typed), else ``kernel`` itself (the dispatcher then picks).
    Call it only with arguments of the types of a call the dispatcher made."""
    signatures = getattr(kernel, "signatures", ())
    if len(signatures) != 1:
        return kernel
    return kernel.overloads[signatures[0]].entry_point
