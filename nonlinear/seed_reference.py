"""The seed thesis's published results (Tables 3.1, 3.2 and section 2.3), to compare against.

These are the thesis's numbers as printed (SI), not ours -- Table 3.2's, and the text's for what
the table has no column for (settling times, peak pump flows; 3A's pump flow is the text's 21 gpm,
though the next paragraph beside Fig. 3.23 says 20.3 gpm); :mod:`nonlinear.check` puts our
nonlinear results beside them value by value.
"""

from __future__ import annotations

__all__ = ["SEED_RESULTS"]

_PSI = 6894.757293168361

#: example name -> the seed's measures (ripple at LF2 [Pa], peak and minimum pressure [Pa],
#: tracking error min/max [%], settling time [s], peak pump flow [m^3/s], cost [$]).
SEED_RESULTS: dict[str, dict[str, float | None]] = {
    "seed_baseline": {"ripple_lf2": 100 * _PSI, "peak_pressure": 3900 * _PSI, "min_pressure": 2300 * _PSI,
                      "error_min": -4.5, "error_max": 4.5, "settling_time": 1.51,
                      "peak_pump_flow": 30 * 6.309019640e-5, "cost": None},
    "seed_close_coupled_0p5gal": {"ripple_lf2": 29 * _PSI, "peak_pressure": 3550 * _PSI,
                                  "min_pressure": 2560 * _PSI, "error_min": -2.6, "error_max": 2.6,
                                  "settling_time": 2.1, "peak_pump_flow": 30 * 6.309019640e-5, "cost": 2200},
    "seed_close_coupled_1p5gal": {"ripple_lf2": 8 * _PSI, "peak_pressure": 3180 * _PSI,
                                  "min_pressure": 2785 * _PSI, "error_min": -1.45, "error_max": 1.2,
                                  "settling_time": 4.1, "peak_pump_flow": 30 * 6.309019640e-5, "cost": 2786},
    "seed_close_coupled_2p0gal": {"ripple_lf2": 5 * _PSI, "peak_pressure": 3140 * _PSI,
                                  "min_pressure": 2840 * _PSI, "error_min": -1.4, "error_max": 0.8,
                                  "settling_time": 5.1, "peak_pump_flow": 30 * 6.309019640e-5, "cost": 3119},
    "seed_rc_filter": {"ripple_lf2": 1 * _PSI, "peak_pressure": 3015 * _PSI, "min_pressure": 2887 * _PSI,
                       "error_min": -0.4, "error_max": 0.04, "settling_time": 1.2,
                       "peak_pump_flow": 18.6 * 6.309019640e-5, "cost": 2400},
    "seed_second_order_3a": {"ripple_lf2": 1 * _PSI, "peak_pressure": 3035 * _PSI, "min_pressure": 2914 * _PSI,
                             "error_min": -0.4, "error_max": 0.17, "settling_time": 1.2,
                             "peak_pump_flow": 21 * 6.309019640e-5, "cost": 1600},
    # Table 3.2 gives 3B no settling time or pump flow; the text does: "a settling time of 1.2 seconds
    # to return to operating pressure" (section 3.3.3, Fig. 3.21) and "the pump flow rate increases to
    # 1.9e-3 m^3/s (30gpm) which is the maximum flow rating of the pump" (Fig. 3.23)
    "seed_second_order_3b": {"ripple_lf2": 8 * _PSI, "peak_pressure": 3127 * _PSI, "min_pressure": 2826 * _PSI,
                             "error_min": -1.3, "error_max": 0.8, "settling_time": 1.2,
                             "peak_pump_flow": 30 * 6.309019640e-5, "cost": 1600},
}
