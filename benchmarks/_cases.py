"""Ship motions the benchmarks share."""

HEAD_SEA = {
    "type": "irregular",
    "spectrum": {"type": "jonswap", "hs": "0.5 m", "tp": "8 s", "gamma": 3.3},
    "rao": {"type": "mss"},  # the MSS supply vessel shipped with the package
    "heading": "180 deg",
    "seed": 1,
    "ramp": "10 s",
    "centre": [0.0, 0.0, 5.0],  # the RAO (keel) reference 5 m below the platform (z down)
}
"""The MSS supply vessel in a JONSWAP head sea, Hs 0.5 m, Tp 8 s (issues 16 and 18)."""
