"""Write the seed thesis's baseline and mitigation cases as built-in example lab files.

Run once after changing the seed parameters: ``python tools/make_seed_examples.py``.
The files are data; this script only saves typing the six mitigation cases by hand.
"""

from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "linhydro" / "examples"

HEADER = """# {title}
# Source: M.S. thesis "Modelling of a Multiactuator Hydraulic System" (the seed), chapters 2-3.
# Every number below is the seed's unless a [[choice]] says otherwise; the choices record where the
# seed disagrees with itself, the value chosen and why.  `linhydro analyze {name}` prints them.

[lab]
reference = "seed"                       # `analyze` adds the audit of the seed's numbers
name = "{title}"
description = "{description}"

[fluid]                                  # Exxon Mobil DTE 25 (seed Table 2.1)
density = "880 kg/m^3"
bulk_modulus = "1.207 GPa"               # choice: inferred from the seed's Table 3.3
kinematic_viscosity = "46 cSt"           # choice: ISO VG 46 at 40 C (seed silent)

[hpu]                                    # MTS 515.30, PID flow source (seed 2.2.2.1, Table 2.2)
node = "hpu"
set_pressure = "3000 psi"
max_flow = "30 gpm"
leakage = "0.5 gpm"
kp = "4.8e-10 m^3/(s*Pa)"
ki = "1e-8 m^3/(s^2*Pa)"
kd = "0 m^3/Pa"

[tank]
pressure = "0 psi"

[analysis]
max_frequency = "100 Hz"
segment_error = 0.05

[[line]]
name = "pump_hose"                       # Table 2.1: 1.5 m of 1.25 in hose at the pump outlet
from = "hpu"
to = "wall"
kind = "hardline"                        # choice: rigid, as the seed's segmented pipeline
length = "1.5 m"
inner_diameter = "31.8 mm"

[[line]]
name = "hardline_1"                      # 8 m from the HPU to LF1 including the hose (2.2.2.6)
from = "wall"
to = "{tap1}"
length = "6.5 m"
inner_diameter = "1 in"

[[line]]
name = "hardline_2"                      # 5 m from LF1 to LF2 (Table 2.1, 2.2.2.6)
from = "{tap1}"
to = "{tap2}"
length = "5 m"
inner_diameter = "1 in"
"""

LOADFRAMES = """
[[loadframe]]
name = "lf1"                             # disturbance generator: 76.2 mm step at 5 s
node = "lf1"
piston_area = "5.148e-3 m^2"             # choice: Table 2.1 says 5.148e-4 m^2
rod_mass = "23.2 kg"
stroke = "167.6 mm"
viscous_friction = "2000 N*s/m"          # choice: seed silent; needed for a stable loop
valve_rated_flow = "15 gpm"
valve_rated_pressure_drop = "1000 psi"
valve_cd = 0.6
kp = "88 1/m"                            # calibrated: seed Table 2.4 gains have no units
ki = "0.088 1/(m*s)"
command = {{ kind = "step", amplitude = "76.2 mm", time = "5 s" }}

[[loadframe]]
name = "lf2"                             # disturbed: 10 Hz, 3 mm sine throughout
node = "lf2"
piston_area = "5.148e-3 m^2"
rod_mass = "23.2 kg"
stroke = "167.6 mm"
viscous_friction = "2000 N*s/m"
valve_rated_flow = "15 gpm"
valve_rated_pressure_drop = "1000 psi"
valve_cd = 0.6
kp = "88 1/m"
ki = "0.088 1/(m*s)"
command = {{ kind = "sine", amplitude = "3 mm", frequency = "10 Hz" }}

[[accumulator]]                          # return-line accumulators, 0.25 gal at 50 psi (3.2.1)
name = "acc_lf1_return"
node = "lf1_return"
side = "return"
volume = "0.25 gal"
precharge = "50 psi"

[[accumulator]]
name = "acc_lf2_return"
node = "lf2_return"
side = "return"
volume = "0.25 gal"
precharge = "50 psi"
"""

CHOICES = """
# ---- where the seed disagrees with itself -------------------------------------------------
[[choice]]
parameter = "loadframe.piston_area"
seed = "5.148e-4 m^2 (Table 2.1, Table 2.3)"
chosen = "5.148e-3 m^2"
reason = "5.148e-4 m^2 cannot carry the flows the seed reports: a 3 mm, 10 Hz sine would draw 1.5 gpm peak, not the 12 gpm of section 2.3, and the 100 kN Landmark 370.10 frame needs 4.8e-3 m^2 at 3000 psi. A decimal slip to 5.148e-3 m^2 gives 106 kN and 15.4 gpm peak for the full 3 mm (the seed's 12 gpm if 78 % of the amplitude is tracked)."

[[choice]]
parameter = "fluid.bulk_modulus"
seed = "not given (Table 2.1 lists density only)"
chosen = "1.207 GPa"
reason = "The seed's capacitances C = V/beta (Table 3.3: 1.57e-12, 4.71e-12, 6.27e-12 m^3/Pa for 0.5, 1.5, 2.0 gal) all imply beta = 1.206-1.208 GPa."

[[choice]]
parameter = "orifice.cd"
seed = "0.7 (section 3.2.2) and 0.6 (Eq. 2.2.1)"
chosen = "0.6"
reason = "The seed's own resistance 7.81e9 Pa s/m^3 for a 4 mm orifice at 8 gpm needs Cd = 0.60 (Cd = 0.7 gives 5.74e9); 0.6 is also the textbook sharp-edged value."

[[choice]]
parameter = "line lengths"
seed = "5 m pump to LF1 including hoses (Table 2.1); 8 m (section 2.2.2.6)"
chosen = "1.5 m hose + 6.5 m hardline to LF1, 5 m to LF2"
reason = "Table 2.1 repeats the 5 m of the single-loadframe tuning rig (Table 2.3); section 2.2.2.6 describes the baseline, 8 m, which with Table 2.1's 'including hoses' makes 1.5 m of hose and 6.5 m of hardline."

[[choice]]
parameter = "accumulator.volume (baseline)"
seed = "1 L (2.2.2.6) and 0.25 gal = 0.94 L (3.2.1)"
chosen = "0.25 gal (0.946 L)"
reason = "0.25 gal is the off-the-shelf size section 3.2.1 names; 1 L is its rounding (5 % apart)."

[[choice]]
parameter = "accumulator.precharge"
seed = "1000 psi given as 6.78 MPa (3.2.1) and 6.89 MPa (Table 2.1)"
chosen = "1000 psi = 6.895 MPa"
reason = "1000 psi is 6.895 MPa; 6.78 MPa is a conversion slip (1.7 %)."

[[choice]]
parameter = "hpu.max_flow"
seed = "1.84e-3 m^3/s (Table 2.1) labelled 30 gpm; 1.9e-3 m^3/s (section 2.3)"
chosen = "30 gpm = 1.893e-3 m^3/s"
reason = "The MTS 515.30 is a 30 gpm unit; 1.84e-3 m^3/s is 29.2 gpm."

[[choice]]
parameter = "loadframe.kp, ki (calibrated)"
seed = "P = 1e-2, I = 1e-5 (Table 2.4), units not given"
chosen = "kp = 88 /m (spool fraction per metre of error), ki = 0.088 /(m s)"
reason = "Without units the gains cannot be used, so kp is the one parameter calibrated: `python tools/calibrate_seed_gains.py` runs the single-loadframe rig of Table 2.3 (example seed_tuning_rig) and minimises the squared relative errors of the 2 cm step's rise (seed 0.11 s) and 2 % settling (seed 0.13 s) times; kp = 88 /m gives 0.085 s and 0.148 s. Both cannot be met at once with the rated 15 gpm valve: the seed's settling/rise ratio of 1.2 needs a velocity limit near 0.15 m/s and a stiff loop, ours saturates at 0.32 m/s. ki keeps the seed's I/P ratio."

[[choice]]
parameter = "loadframe.viscous_friction"
seed = "not given"
chosen = "2000 N s/m"
reason = "With no friction a critically lapped valve at null gives the actuator's 400 Hz hydraulic resonance no damping, and the position loop is unstable (Routh); 2000 N s/m (damping ratio 0.017) is a typical seal friction. Uncertain: calibrate it."

[[choice]]
parameter = "servovalve maximum area"
seed = "3.56e-4 m^2 (Table 2.1)"
chosen = "from the rating: 1.78e-5 m^2 per land (Eq. 2.2.11 with 500 psi per land)"
reason = "Eq. 2.2.11 with the seed's own 15 gpm at 1000 psi gives 1.26e-5 m^2 (1000 psi across one land) or 1.78e-5 m^2 (across two); 3.56e-4 m^2 is 20-28 times larger and would pass 500 gpm."

[[choice]]
parameter = "accumulator capacitance"
seed = "C = V/beta (Eq. 3.2.4)"
chosen = "C = V_gas/(n P) of the gas-charged accumulator"
reason = "V/beta treats the accumulator as a volume of oil; its gas is 19 times more compliant (0.5 gal at 1000/3000 psi, n = 1.4: 2.98e-11 vs 1.57e-12 m^3/Pa). The seed's convention is kept as an option (--seed-capacitance) to reproduce Table 3.3."
"""

FILTER_CHOICE = """
[[choice]]
parameter = "orifice.operating_flow"
seed = "8 gpm, LF2's mean flow (section 3.2.2), for every orifice"
chosen = "8 gpm, stated on each orifice"
reason = "Kept to compare with the seed; with the chosen piston area the 10 Hz, 3 mm sine's mean flow is 9.8 gpm, and an idle loadframe's orifice (no mean flow) has almost no small-signal resistance."
"""


def acc(name, node, vol):
    return f"""
[[accumulator]]
name = "{name}"
node = "{node}"
volume = "{vol}"
precharge = "1000 psi"
polytropic_exponent = 1.4
"""


def orifice(name, a, b, d):
    return f"""
[[orifice]]
name = "{name}"
from = "{a}"
to = "{b}"
diameter = "{d}"
cd = 0.6
operating_flow = "8 gpm"
"""


RETURN_LINES = """
# ---- the return side: "a pressure and return flow line to both loadframes" (2.2.2.6) ----------
# The seed gives no return-line dimensions: they mirror the pressure lines (choice below).

[[line]]
name = "return_hose"
from = "wall_return"
to = "tank"
kind = "hardline"
length = "1.5 m"
inner_diameter = "31.8 mm"

[[line]]
name = "return_1"
from = "lf1_return"
to = "wall_return"
length = "6.5 m"
inner_diameter = "1 in"

[[line]]
name = "return_2"
from = "lf2_return"
to = "lf1_return"
length = "5 m"
inner_diameter = "1 in"

[[choice]]
parameter = "line.return_*"
seed = "return lines named (2.2.2.6), not dimensioned"
chosen = "1.5 m of 31.8 mm hose, 6.5 m and 5 m of 1 in line, mirroring the pressure side"
reason = "The seed's lab runs 'a pressure and return flow line to both loadframes' along the same walls; with the valves returning into them the return accumulators (0.25 gal, 50 psi, section 3.2.1) act, which they cannot with the return at tank pressure."
"""


SIMSCAPE_CHOICES = """
# ---- seed_simscape_*: what the seed's Simscape model left open, calibrated to its results -------
[[choice]]
parameter = "servovalve rated flow (calibrated)"
seed = "15 gpm at 1000 psi and 3.56e-4 m^2 (Table 2.1); LF1 draws a 78 gpm peak (section 2.3)"
chosen = "41.9 gpm at 1000 psi"
reason = "The seed's valve data disagree with each other and with its results: 15 gpm at 1000 psi passes about 27 gpm from 3000 psi, 3.56e-4 m^2 about 450 gpm, and the seed's LF1 drew 78 gpm. These seed_simscape_* examples reproduce the seed's model, so the rating is the one value that makes LF1's baseline peak 78 gpm (`python tools/calibrate_seed_simscape.py`). The seed_* examples keep the physical 15 gpm rating."

[[choice]]
parameter = "loadframe.kp, ki (calibrated with that valve)"
seed = "P = 1e-2, I = 1e-5 (Table 2.4), units not given"
chosen = "kp = 29.8 /m, ki = 0.0298 /(m s)"
reason = "Calibrated as in the seed_* examples, on the 2 cm step of the tuning rig (`python tools/calibrate_seed_gains.py --valve-flow '41.9 gpm'`: rise 0.086 s, settling 0.150 s); kp times the valve's flow gain is what the small-signal loop sees, so kp falls as the valve grows (88 /m x 15/41.9 = 31.5 /m)."

[[choice]]
parameter = "hpu.anti_windup_time (calibrated)"
seed = "not given; a Simscape PID block"
chosen = "0 s: no anti-wind-up"
reason = "Simulink's PID block has no anti-wind-up unless one is chosen, and the seed's pump behaves as if its integrator wound up: held at 30 gpm until the demand is met at 5.5 s, then at 0 gpm, rising again only at 7.25 s (section 2.3, Fig. 3.11). With it the baseline overshoot reaches the seed's 3900 psi; with the 10 ms anti-wind-up of the seed_* examples it stays near 3300 psi. A real pressure compensator has no integrator to wind up; the seed_* examples are the physical ones."
"""

#: choices of the seed_* examples that the seed_simscape_* ones replace
_REPLACED = ("servovalve maximum area", "loadframe.kp, ki (calibrated)")


def _simscape(text):
    """The same lab as the seed's Simscape model had it: calibrated valve and gains, a winding-up pump."""
    text = text.replace('kd = "0 m^3/Pa"\n', 'kd = "0 m^3/Pa"\nanti_windup_time = "0 s"                 # calibrated: '
                        'Simscape PID, no anti-wind-up\n', 1)
    text = text.replace('valve_rated_flow = "15 gpm"', 'valve_rated_flow = "41.9 gpm"')
    text = text.replace('kp = "88 1/m"                            #', 'kp = "29.8 1/m"                          #')
    text = text.replace('kp = "88 1/m"', 'kp = "29.8 1/m"').replace('ki = "0.088 1/(m*s)"', 'ki = "0.0298 1/(m*s)"')
    blocks = text.split("\n[[choice]]\n")
    keep = [b for b in blocks if not any(f'parameter = "{r}"' in b for r in _REPLACED)]
    return "\n[[choice]]\n".join(keep) + SIMSCAPE_CHOICES


def write(name, title, description, body, filters=False, returns=False):
    tap1, tap2 = ("lf1", "lf2") if not filters else ("tap1", "tap2")
    text = HEADER.format(title=title, name=name, description=description, tap1=tap1, tap2=tap2)
    lfs = LOADFRAMES.format()
    if returns:
        for i in (1, 2):
            lfs = lfs.replace(f'node = "lf{i}"\n', f'node = "lf{i}"\nreturn_node = "lf{i}_return"\n', 1)
        body += RETURN_LINES
    text += lfs + body + CHOICES + (FILTER_CHOICE if filters else "")
    (OUT / f"{name}.toml").write_text(text)
    if name in SEED_CASES:
        sim = name.replace("seed_", "seed_simscape_", 1)
        text = text.replace(f"`linhydro analyze {name}`", f"`linhydro analyze {sim}`")
        text = text.replace(f'name = "{title}"', f'name = "{title}, as the seed\'s Simscape model"', 1)
        (OUT / f"{sim}.toml").write_text(_simscape(text))


#: the seed's seven cases; each is also written as seed_simscape_<case> (see SIMSCAPE_CHOICES)
SEED_CASES = ("seed_baseline", "seed_close_coupled_0p5gal", "seed_close_coupled_1p5gal",
              "seed_close_coupled_2p0gal", "seed_rc_filter", "seed_second_order_3a", "seed_second_order_3b")


RIG = """# Seed loadframe tuning rig (thesis section 2.2.2.4.3-4, Table 2.3, Fig. 2.19)
# One Landmark loadframe on the 515.30 HPU through 5 m of 1 in hardline; a 2 cm step.
# The seed measured a rise time (10-90 %) of 0.11 s and a 2 % settling time of 0.13 s.

[lab]
reference = "seed"
name = "Seed tuning rig (Table 2.3)"
description = "One loadframe, 5 m of hardline, 2 cm step at 1 s (section 2.2.2.4.4)."

[fluid]
density = "880 kg/m^3"
bulk_modulus = "1.207 GPa"
kinematic_viscosity = "46 cSt"

[hpu]
node = "hpu"
set_pressure = "3000 psi"
max_flow = "30 gpm"
leakage = "0.5 gpm"
kp = "4.8e-10 m^3/(s*Pa)"
ki = "1e-8 m^3/(s^2*Pa)"

[analysis]
max_frequency = "100 Hz"

[[line]]
name = "hardline"
from = "hpu"
to = "lf1"
length = "5 m"
inner_diameter = "1 in"

[[accumulator]]
name = "acc_lf1"
node = "lf1"
volume = "0.25 gal"
precharge = "1000 psi"
"""


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    lf1 = LOADFRAMES.split("[[loadframe]]")[1]
    lf1 = lf1.replace('command = {{ kind = "step", amplitude = "76.2 mm", time = "5 s" }}',
                      'command = {{ kind = "step", amplitude = "20 mm", time = "1 s" }}')
    (OUT / "seed_tuning_rig.toml").write_text(RIG + "\n[[loadframe]]" + lf1.format() + CHOICES)
    write("seed_baseline", "Seed baseline (thesis section 2.2.2.6)",
          "Two loadframes on one 30 gpm HPU; LF1 steps 76.2 mm at 5 s, LF2 tracks a 10 Hz 3 mm sine.",
          acc("acc_lf1", "lf1", "0.25 gal") + acc("acc_lf2", "lf2", "0.25 gal"))
    write("seed_baseline_return_lines", "Seed baseline with its return lines (section 2.2.2.6)",
          "The baseline with the valves returning through return lines and their 0.25 gal accumulators.",
          acc("acc_lf1", "lf1", "0.25 gal") + acc("acc_lf2", "lf2", "0.25 gal"), returns=True)
    for tag, vol in (("0p5", "0.5"), ("1p5", "1.5"), ("2p0", "2.0")):
        write(f"seed_close_coupled_{tag}gal", f"Seed case 1: close-coupled {vol} gal (Table 3.1)",
              f"Baseline with {vol} gal close-coupled accumulators at both loadframes.",
              acc("acc_lf1", "lf1", f"{vol} gal") + acc("acc_lf2", "lf2", f"{vol} gal"))
    rc = ""
    for i in (1, 2):
        rc += orifice(f"orifice_lf{i}", f"tap{i}", f"lf{i}", "4 mm") + acc(f"acc_lf{i}", f"lf{i}", "0.5 gal")
    write("seed_rc_filter", "Seed case 2: RC filter, 0.5 gal + 4 mm (section 3.2.2)",
          "Baseline with a 4 mm orifice and a 0.5 gal accumulator at each loadframe.", rc, filters=True)
    for tag, d, what in (("3a", "4 mm", "equal orifices to case 2"),
                         ("3b", "5.656 mm", "the seed's 'equal resistance' orifices")):
        body = ""
        for i in (1, 2):
            body += orifice(f"orifice_lf{i}_a", f"tap{i}", f"f{i}", d) + acc(f"acc_lf{i}_a", f"f{i}", "0.25 gal")
            body += orifice(f"orifice_lf{i}_b", f"f{i}", f"lf{i}", d) + acc(f"acc_lf{i}_b", f"lf{i}", "0.25 gal")
        write(f"seed_second_order_{tag}", f"Seed case {tag.upper()}: 2nd-order RC, 2 x 0.25 gal + 2 x {d}",
              f"Baseline with two orifice-accumulator stages at each loadframe ({what}).", body,
              filters=True)


if __name__ == "__main__":
    main()
