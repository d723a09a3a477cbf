#!/usr/bin/env python3
"""The README's picture of the model's predictions, from `vvl predict --csv`.

    vvl predict scenes/reference.json --out scenes/predictions.md --csv predictions.csv
    plot_predictions.py predictions.csv scenes/predictions.png

One panel per axis (supply pressure, clearance, oil temperature, engine speed, air,
friction): the response of each single step against the axis' value, at 0.1 MPa
(blue) and 0.2 MPa (orange) supply (black on the pressure axis); solid lines are the
steps towards higher lift (the load opposes them), dashed the load-assisted steps
towards lower lift. A step not reached within the 1.2 s between commands is an x at
the top edge; a step that did not start from its lock (the one before it did not
arrive) is left out. The grey band is the paper's prototype, 0.4-0.5 s at 0.2 MPa and
2000 rpm.

Needs matplotlib (tools/requirements-plot.txt, pinned).
"""
import csv
import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
import matplotlib.pyplot as plt  # noqa: E402

TOP_S = 1.25
PROTOTYPE_S = (0.4, 0.5)
COLOURS = {0.1: "tab:blue", 0.2: "tab:orange"}
TITLES = {
    "supply_pressure": "supply pressure (MPa)",
    "clearance": "clearance (× calibrated, axial and radial)",
    "oil_temperature": "oil temperature (°C)",
    "engine_speed": "engine speed (rpm, crank)",
    "air_fraction": "air in the oil (% by volume)",
    "friction": "friction coefficient μ (every pair, slide guide)",
}
HIGHER = ("low → middle", "middle → high")


MARKERS = {"low → middle": "o", "middle → high": "s", "high → middle": "^", "middle → low": "v"}


def main(src, dst):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    rows = list(csv.DictReader(open(src, encoding="utf-8")))
    axes = list(dict.fromkeys(r["axis"] for r in rows))
    switches = list(dict.fromkeys(r["switch"] for r in rows))
    fig, grid = plt.subplots(2, 3, figsize=(14, 8.8), constrained_layout=True)
    for ax, name in zip(grid.flat, axes):
        here = [r for r in rows if r["axis"] == name]
        own = [float(r["value"]) for r in here if r["reference"] == "1"]
        if own:
            ax.axvline(own[0], color="0.6", lw=0.8, ls=":")
        if name == "supply_pressure":
            ax.fill_between([0.19, 0.21], *PROTOTYPE_S, color="0.75")
            groups = [(0.1, here)]  # the pressure is the axis: one colour
            colour_of = lambda p: "black"  # noqa: E731
        else:
            if name == "friction":
                ax.axhspan(*PROTOTYPE_S, color="0.85")
            groups = [(p, [r for r in here if float(r["supply_pressure_mpa_g"]) == p]) for p in (0.1, 0.2)]
            colour_of = COLOURS.get
        for p, rs in groups:
            colour = colour_of(p)
            for sw in switches:
                pts = [r for r in rs if r["switch"] == sw]
                xs = [float(r["value"]) for r in pts]
                ys = [float(r["response_s"]) if r["response_s"] else None for r in pts]
                ax.plot(
                    [x for x, y in zip(xs, ys) if y is not None],
                    [y for y in ys if y is not None],
                    "-" if sw in HIGHER else "--",
                    marker=MARKERS.get(sw, "o"),
                    ms=4,
                    color=colour,
                )
                # Not reached (started from its lock): an x at the top edge.
                missed = [x for x, y, r in zip(xs, ys, pts) if y is None and r["started"] == "1"]
                if missed:
                    ax.plot(missed, [TOP_S] * len(missed), "x", color=colour, ms=8, mew=2)
        ax.set_title(TITLES.get(name, name), fontsize=10)
        ax.set_ylim(0.0, TOP_S + 0.05)
        ax.set_ylabel("response (s)")
        ax.grid(alpha=0.3)
    handles = [
        Line2D([], [], color="black", ls="-" if sw in HIGHER else "--", marker=MARKERS.get(sw, "o"), label=sw)
        for sw in switches
    ]
    handles += [Line2D([], [], color=c, lw=3, label=f"{p} MPa supply") for p, c in COLOURS.items()]
    handles += [
        Line2D([], [], color="black", ls="", marker="x", mew=2, label="not reached within 1.2 s"),
        Patch(color="0.8", label="prototype 0.4–0.5 s at 0.2 MPa (paper)"),
        Line2D([], [], color="0.6", ls=":", label="the reference scene's value"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8.5)
    fig.suptitle(
        "vvl predictions: single-step response of the reference design (contact load, friction), "
        "one condition at a time; solid: towards higher lift (load opposes), dashed: towards lower lift",
        fontsize=10.5,
    )
    tmp = dst + ".tmp.png"
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, dst)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
