"""Named motion-sensor grades: one line per preset, read by :class:`.MotionSensorParams`.

A preset is a table of :class:`~stewart_pin.ship.sensor.MotionSensorParams` fields (SI units);
``preset = "mru-high-grade"`` in a ``[sensor]`` table starts from it and any other key of the
table overrides it.

Sources of the datasheet figures (accuracies are the makers' RMS figures):

* Kongsberg Seatex, "5th generation MRU products" (product presentation, 2013; public copy at
  https://www.scribd.com/document/495093435/1-MRU-5th-gen-PHF): roll/pitch accuracy MRU 5+
  0.01 deg, MRU 5 0.02 deg, MRU H 0.05 deg; heave 5 cm (or 5 %) for periods up to 25 s;
  acceleration accuracy MRU 5+ 0.001 m/s^2, MRU 5 and MRU H 0.01 m/s^2; 200 Hz output
  (5th generation).
* Kongsberg Seatex MRU 5 technical description (third generation, as summarised at
  https://www.chnfcs.com/manual/KONGSBERG-Seatex-MRU-5.html): 0.03 deg dynamic roll/pitch,
  heave 5 cm or 5 %, output up to 100 Hz.
* SBG Systems, Apogee series hardware manual (APOGEEHM.1.5, sect. 2.3.2): real-time heave
  5 cm or 5 % for periods 0-20 s, roll/pitch 0.008-0.01 deg with GNSS aiding.
* The Kongsberg EM3000 attitude datagram (public in the Kongsberg EK80 interface help):
  resolution 0.01 deg for roll, pitch and heading and 1 cm for heave: the quantisation of the
  entry-level preset's output format.

What the datasheets leave open, chosen as an offshore engineer would expect (and so marked):

* The stated roll/pitch accuracy is split evenly (in quadrature) between white noise and a
  first-order Gauss-Markov bias drift with a 300 s correlation time (MEMS bias instability).
* Angular-rate noise is not on the datasheets: 0.02, 0.04 and 0.08 deg/s per sample, the
  angle random walk of tactical, industrial and entry MEMS gyros sampled at 100-200 Hz.
* The unit's heave comes from its accelerometers through a second-order high-pass filter whose
  corner period is four times the longest stated heave period (100 s for 25 s): the gain error
  at the stated periods is below 0.2 %; its phase lead at wave periods (6.5 deg at 8 s) is the
  real-time heave error the datasheets' "5 %" hides. The accelerometer bias drift is set so the
  static heave offset it causes through that filter stays within the stated 5 cm.
* Latency (transmission and processing up to the control computer): 2, 5 and 10 ms.
* No white noise on the heave, surge and sway or their rates: the unit computes them by
  integrating its accelerometers, so their errors are the filtered accelerometer errors and the
  filter's own (modelled), plus the output quantum.
* Heading is given the roll/pitch accuracy (the units quote heading only with GNSS aiding).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["SENSOR_PRESETS"]

_DEG = math.pi / 180.0


def _grade(angle_deg, rate_deg_s, accel, rate_hz, latency, accel_drift, resolution_deg):
    half = angle_deg / math.sqrt(2.0) * _DEG
    return {
        "angle_noise": half, "angle_bias_instability": half,
        "angular_rate_noise": rate_deg_s * _DEG, "acceleration_noise": accel,
        "acceleration_bias_instability": accel_drift, "bias_correlation_time": 300.0,
        "position_noise": 0.0, "velocity_noise": 0.0, "heave_filter_period": 100.0,
        "angular_acceleration": "differenced", "angle_resolution": resolution_deg * _DEG,
        "position_resolution": 0.001 if resolution_deg < 0.01 else 0.01,
        "sample_rate": rate_hz, "latency": latency,
    }  # fmt: skip


SENSOR_PRESETS: dict[str, dict[str, Any]] = {
    "mru-high-grade": _grade(0.01, 0.02, 0.001, 200.0, 0.002, 5e-5, 0.001),  # MRU 5+
    "mru-standard": _grade(0.02, 0.04, 0.01, 100.0, 0.005, 1e-4, 0.001),  # MRU 5
    "mru-basic": _grade(0.05, 0.08, 0.01, 100.0, 0.010, 2e-4, 0.01),  # MRU H, EM3000 format
}
"""Every named sensor grade (see the module docstring for the sources)."""
