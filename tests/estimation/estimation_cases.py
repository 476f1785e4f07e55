"""The seas the estimator's tests share."""

IRREGULAR_SEA = {
    "type": "irregular",
    "spectrum": {"type": "jonswap", "hs": "2 m", "tp": "8 s", "gamma": 3.3},
    "rao": {"type": "closed-form", "length": "82.8 m", "beam": "18 m", "draft": "6 m",
            "block_coefficient": 0.65, "gm": "2.1 m", "roll_period": "10 s"},
    "heading": "150 deg",
    "seed": 7,
    "ramp": "5 s",
}  # fmt: skip
"""A JONSWAP sea (Hs 2 m, Tp 8 s) on a closed-form supply-vessel RAO, 150 deg heading."""
