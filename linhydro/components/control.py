"""The PID law both controllers share (the pump's pressure loop, a loadframe's position loop).

One realisation, written once for both models: the linear one is
:func:`linhydro.linear.pid_state_space` (states ``[integral z, derivative filter d]``)::

    u = kp e + ki z + (kd / tau) (e - d / tau),   dz/dt = e,   dd/dt = e - d / tau

i.e. ``kp + ki/s + kd s/(tau s + 1)``; the nonlinear one, :func:`pid_law`, is the same plus the
output limit and its anti-wind-up.

Anti-wind-up by back-calculation (Astrom & Hagglund, *PID Controllers: Theory, Design and
Tuning*, 2nd ed., 1995, section 3.5, Fig. 3.12): the difference between the limited and the
unlimited controller output feeds the integrator back with the tracking time constant ``T_t``::

    dz/dt = e + (sat(u) - u) / (ki T_t)       (ki dz/dt = ki e + (v - u) / T_t)

It acts on the *whole* output u: while the proportional term alone holds the output at its limit
the integrator is pulled back as well, instead of winding up behind it.  ``T_t = inf`` switches it
off (the integrator winds up at the limit, as Simulink's PID block does by default).  The pump's
pressure loop uses it (``integral_only=False``).

The loadframes' position loops instead clamp the integral term alone into the output range
(``integral_only=True``: ``dz/dt = e + (sat(I) - I)/(ki T_t)``, ``I = ki z``).  Their loops are
proportional in all but name (seed Table 2.4: ``Ti = kp/ki = 1000 s``): back-calculation on the
whole output would leave the integrator at ``sat(u) - kp e`` after a saturated step -- for the
seed's 2 cm step ``-0.76``, an offset that the integral action unwinds only over ``Ti``, so the
piston would stop 4.5 mm short of its command for minutes.  Clamping the integral leaves the step
as the P loop makes it, which is what the seed's tuning (Table 2.3) describes.
"""

from __future__ import annotations

__all__ = ["pid_law"]


def pid_law(e: float, z: float, d: float, kp: float, ki: float, kd: float, tau: float,
            lo: float, hi: float, t_track: float, integral_only: bool) -> tuple[float, float, float]:
    """Limited PID output and its two states' rates.

    Parameters
    ----------
    e : float
        Control error (set point less measurement).
    z, d : float
        Integral state and derivative-filter state.
    kp, ki, kd : float
        Gains; ``ki = 0`` (no integral action) holds z at 0, ``kd = 0`` holds d at 0.
    tau : float
        Derivative filter time constant [s] (> 0 where kd != 0).
    lo, hi : float
        Output limits.
    t_track : float
        Anti-wind-up tracking time constant [s]; ``math.inf`` for none.
    integral_only : bool
        Track the integral term alone into ``[lo, hi]`` instead of the whole output (module docstring).

    Returns
    -------
    (float, float, float)
        ``sat(u)``, ``dz/dt``, ``dd/dt``.
    """
    u = kp * e + ki * z
    if kd != 0.0:
        u += kd / tau * (e - d / tau)
        dd = e - d / tau
    else:
        dd = -d
    v = min(max(u, lo), hi)
    if ki > 0.0:
        if integral_only:
            i_term = ki * z
            dz = e + (min(max(i_term, lo), hi) - i_term) / (ki * t_track)
        else:
            dz = e + (v - u) / (ki * t_track)
    else:
        dz = -z
    return v, dz, dd
