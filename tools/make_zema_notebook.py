"""Write notebooks/03_zema_rig.ipynb (python tools/make_zema_notebook.py): edit this, not the notebook."""
import nbformat as nbf

nb = nbf.v4.new_notebook()
md, code = nbf.v4.new_markdown_cell, nbf.v4.new_code_cell
nb.cells = [
md("""# 03 — The loop on a real rig: the ZeMA test rig's working circuit

Real measurements (UCI dataset 447, Helwig et al., I2MTC 2015; CC BY 4.0), vendored in
`linhydro/examples/zema/`.  The lab file `zema_rig` (written by `tools/make_zema_lab.py`) says
which values are measured from the data, which assumed and which are `[[uncertain]]`.
Here: simulate it, calibrate it on cycle 1789 (130 bar), check it on the repeat cycle 1791, and
let the loop look at the 115 bar cycle 1921 with the lab still saying 130 bar."""),
code("""from importlib import resources
from pathlib import Path

import matplotlib.pyplot as plt

from linhydro.lab import load_lab
from nonlinear.calibration.fit import fit, parse_fit_spec, simulate_like
from nonlinear.calibration.data import read_measurements
from nonlinear.calibration.effects import trace
from nonlinear.calibration.paths import get_param

DATA = Path(str(resources.files("linhydro") / "examples" / "zema"))
lab = load_lab("zema_rig")
meas = read_measurements(DATA / "c1789_acc130.data.toml", lab)
print(meas.source)
print({n: v.size for n, v in meas.signals.items()})"""),
md("The lab file's model before any fit, against cycle 1789:"),
code("""model = simulate_like(lab, meas)
fig, axs = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
for ax, n in zip(axs, meas.signals, strict=True):
    t = meas.time_of(n)
    scale = 1e5 if n.endswith("pressure") else 1e-3 / 60
    ax.plot(t, meas.signals[n] / scale, "k", lw=0.8, label="measured")
    ax.plot(t, model[n] / scale, "C1", lw=0.8, label="lab file")
    ax.set_ylabel(n + (" [bar]" if scale == 1e5 else " [l/min]"))
axs[0].legend()
axs[-1].set_xlabel("t [s]")"""),
md("""Calibrate the `[[uncertain]]` parameters, each signal weighted by its own measurement noise
(`--weighting noise`), and report fit % per signal:"""),
code("""specs = [parse_fit_spec(f"{u['parameter']}={u['range']}", lab) for u in lab.raw["uncertain"]]
res = fit(lab, meas, specs, weighting="noise")
for p, v in res.params.items():
    lo, hi = v["ci95"]
    print(f"{p:34s} {v['initial']:.4g} -> {v['value']:.4g} {v['unit']}  (95 % {lo:.3g} .. {hi:.3g})")
for n in res.before:
    print(f"{n:14s} fit {res.before[n]['fit_percent']:6.2f} % -> {res.after[n]['fit_percent']:6.2f} %, "
          f"NRMSE {res.before[n]['nrmse']:.4f} -> {res.after[n]['nrmse']:.4f}")"""),
md("The repeat cycle 1791, nothing refitted (the noise floor, and a guard against over-fitting):"),
code("""rep = fit(res.lab, read_measurements(DATA / "c1791_acc130.data.toml", lab), [], weighting="noise")
for n, r in rep.after.items():
    print(f"{n:14s} fit {r['fit_percent']:6.2f} %  (cycle 1789: {res.after[n]['fit_percent']:6.2f} %)")"""),
md("""Let the loop add what the model lacks on this healthy cycle: whatever it finds here the model
lacks everywhere, so it becomes part of the calibrated lab."""),
code("""tr130 = trace(res.lab, meas, weighting="noise")
for a in tr130.accepted:
    print(f"{a['effect']:22s} {a['path']:28s} {a['value']:.4g}  (95 % {a['ci95'][0]:.3g} .. {a['ci95'][1]:.3g})")
cal = tr130.lab"""),
md("""The 115 bar cycle 1921, the lab still saying 130 bar, as a user who does not know what changed
would run it:"""),
code("""m115 = read_measurements(DATA / "c1921_acc115.data.toml", lab)
tr115 = trace(cal, m115, weighting="noise")
p_cal = get_param(cal, "accumulator.acc.precharge")


def show(a, how):
    if a["path"].endswith("precharge"):
        print(f"{how}: {a['effect']} {a['path']} {a['value']/1e5:.1f} bar "
              f"(95 % {a['ci95'][0]/1e5:.1f} .. {a['ci95'][1]/1e5:.1f})")
        r = a["value"] / p_cal
        print(f"   against the calibrated {p_cal/1e5:.1f} bar: ratio {r:.3f} (labels 115/130 = {115/130:.3f}), "
              f"i.e. {130 * r:.1f} bar on the label's scale")
    else:
        print(f"{how}: {a['effect']} {a['path']} {a['value']:.4g} (95 % {a['ci95'][0]:.4g} .. {a['ci95'][1]:.4g})")


for a in tr115.accepted:
    show(a, "accepted")
    for b in a["alternatives"]:       # as good on BIC: the data cannot tell them apart
        show(b, "   or equally")
before = simulate_like(cal, m115)
after = simulate_like(tr115.lab, m115)
t = m115.time_of("ps1.pressure")
fig, ax = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
ax[0].plot(t, m115.signals["ps1.pressure"] / 1e5, "k", lw=0.8, label="measured (115 bar)")
ax[0].plot(t, before["ps1.pressure"] / 1e5, "C1", lw=0.8, label="calibrated at 130 bar")
ax[0].plot(t, after["ps1.pressure"] / 1e5, "C2", lw=0.8, label="with the effect found")
ax[0].set_xlim(0, 2)
ax[0].set_ylabel("PS1 [bar]")
ax[0].legend()
ax[1].plot(t, (m115.signals["ps1.pressure"] - before["ps1.pressure"]) / 1e5, "C1", lw=0.8)
ax[1].plot(t, (m115.signals["ps1.pressure"] - after["ps1.pressure"]) / 1e5, "C2", lw=0.8)
ax[1].set_ylabel("residual [bar]")
ax[1].set_xlabel("t [s]")"""),
md("""The loop names the accumulator's gas.  Its precharge and its polytropic exponent explain this
cycle alike (their BICs a few units apart): above its precharge the gas fixes only V_T p0^(1/n) over
the narrow band it works in, so the loop accepts one and reports the other as an equal alternative.

Why 77 bar and not 115: the calibration on the 130 bar cycle already moved the lumped
accumulator's precharge to about 85 bar (with a lower bulk modulus): one accumulator at one node
stands for the rig's several, the valves are static, and above its precharge an accumulator's
rise fixes only V_T p0^(1/n), so volume and precharge trade against each other.  What the loop
measures is the *change* from the calibrated state, and that comes within about 2 % of the labels'
ratio; on the label's scale the estimate is about 118 bar.  See the issue-6 and issue-5 notes."""),
]
nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
nbf.write(nb, "notebooks/03_zema_rig.ipynb")
