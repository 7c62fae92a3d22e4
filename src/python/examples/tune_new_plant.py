"""Tune a plant file from Python and plot the tuned against the published gains.

    PYTHONPATH=build/python python3 src/python/examples/tune_new_plant.py [PLANT] [BUDGET]

PLANT is a shipped tune config's name (default duffing: the Duffing oscillator of
problems/duffing.plant.ini); BUDGET the global evaluations per search (default 150). Prints the
gain sets and, where matplotlib is installed, writes tune_new_plant.png.
"""

import sys

import smctune

plant = sys.argv[1] if len(sys.argv) > 1 else "duffing"
budget = int(sys.argv[2]) if len(sys.argv) > 2 else 150

# The same problem `smctune tune configs/<plant>.tune.ini --budget N` solves, two searches.
config = smctune.load_config(plant, {"tune.searches": 2}, budget=budget)
result = smctune.tune(config, observer=lambda e: e["event"] == "stage" and print(
    f"{e['controller']}: {e['stage']} stage, up to {e['budget']} evaluations"))
for g in result.gain_sets:
    print(f"{g.name:18s} J = {g.J:.4f}  robust objective {g.robust_objective:.5f}")

# The winner and the published INTSMC gains on the nominal case (as the report runs it).
runs = {g.name: smctune.simulate(gains=g) for g in (result.gain_set(), result.gain_set("published_intsmc"))}
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
if plt is not None:
    fig, (ax_e, ax_u) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for name, r in runs.items():
        (e_name, e_unit), (u_name, u_unit) = r.columns["errors"][0], r.columns["u"][0]
        ax_e.plot(r.t, r.errors[:, 0], label=name)
        ax_u.plot(r.t, r.u[:, 0], label=name)
    ax_e.set_ylabel(f"{e_name} ({e_unit})")
    ax_u.set_ylabel(f"{u_name} ({u_unit})")
    ax_u.set_xlabel("time (s)")
    ax_e.legend()
    fig.savefig("tune_new_plant.png", dpi=100)
    print("wrote tune_new_plant.png")
