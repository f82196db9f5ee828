#!/usr/bin/env python3
"""Writes the example photometry and schemes in examples/ (run from the repository root).

The photometry is synthetic (so it can ship with the project): a full-cut-off LED street
lantern in EULUMDAT form, no symmetry (Isym 0), C 0-345 step 15, gamma 0-180 step 5. C0 runs
along the road, C90 is the street side. Shape (cd/klm, gamma <= 90 only):
    I = 140 cos(g) + 330 exp(-((g-64)/11)^2) |cos C|^1.5 (1 + 0.45 sin C) + 60 exp(-((g-50)/15)^2) max(sin C, 0)
tapered to 0 at gamma = 90 by (1 - (g/90)^6).
Re-running the script gives the same bytes.
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))

C = [15 * i for i in range(24)]
G = [5 * j for j in range(37)]


def intensity(c, g):
    if g >= 90:
        return 0.0
    cr, gr = math.radians(c), math.radians(g)
    v = 140 * math.cos(gr)
    v += 330 * math.exp(-(((g - 64) / 11) ** 2)) * abs(math.cos(cr)) ** 1.5 * (1 + 0.45 * math.sin(cr))
    v += 60 * math.exp(-(((g - 50) / 15) ** 2)) * max(math.sin(cr), 0.0)
    return v * (1 - (g / 90) ** 6)


def ldt(name, lamp_flux, watts):
    table = [[round(intensity(c, g), 1) for g in G] for c in C]
    lines = [
        "roadlux examples (synthetic)",
        "3",  # Ityp: point source, other symmetry
        "0",  # Isym: none
        str(len(C)), "15", str(len(G)), "5",
        "synthetic",
        name,
        "RLX-" + name.split()[0],
        name.replace(" ", "_") + ".ldt",
        "roadlux 2026-12-12",
        "600", "250", "100",  # luminaire length, width, height, mm
        "500", "200", "0", "0", "0", "0",  # luminous area and its heights, mm
        "100",  # downward flux fraction, %
        "74",  # LOR, % (the table integrates to 73.6 %)
        "1.0",  # intensity conversion factor
        "0",  # tilt during measurement
        "1",  # lamp sets
        "1", "LED", str(lamp_flux), "4000", "70", str(watts),
    ]
    lines += ["0.5"] * 10  # direct ratios (unused here)
    lines += [str(c) for c in C]
    lines += [str(g) for g in G]
    for row in table:
        lines += [f"{v:.1f}" for v in row]
    return "\r\n".join(lines) + "\r\n"


def write(name, obj):
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(obj, f, indent=2, ensure_ascii=False)
        f.write("\n")


lantern = ldt("Street lantern 6000 lm", 6000, 42)
with open(os.path.join(HERE, "photometry", "street-lantern.ldt"), "w", newline="") as f:
    f.write(lantern)

# 1. Two-lane M-class street with footways: one row on the south kerb, overhanging 0.5 m;
#    flux_factor 2 = the 12 000 lm package of the lantern. Meets M4 and P3.
#    power_w is always the system power at flux factor 1 (the lantern's 42 W); the default
#    power model draws power_w x flux_factor (84 W here).
write("two-lane-m-class.json", {
    "name": "Two-lane M4 street with footways",
    "profile": [
        {"id": "footway-south", "kind": "footway", "width": 2.0, "class": "P3"},
        {"id": "road", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": "R3", "class": "M4"},
        {"id": "footway-north", "kind": "footway", "width": 2.0, "class": "P3"},
    ],
    "rows": [{
        "photometry": {"ldt": lantern},
        "y": 2.5, "x_offset": 0.0, "spacing": 27.0, "height": 10.0, "tilt": 0.0,
        "maintenance_factor": 0.8, "flux_factor": 2.0, "power_w": 42.0,
    }],
})

# 2. Dual carriageway, twin central luminaires in a 3 m median. Meets M3 on both.
write("dual-carriageway-twin-central.json", {
    "name": "Dual carriageway, twin central, M3",
    "profile": [
        {"id": "verge-south", "kind": "verge", "width": 1.5},
        {"id": "eastbound", "kind": "carriageway", "width": 7.0, "lanes": 2, "traffic": "one_way",
         "direction": "+x", "surface": "R3", "class": "M3"},
        {"id": "median", "kind": "median", "width": 3.0},
        {"id": "westbound", "kind": "carriageway", "width": 7.0, "lanes": 2, "traffic": "one_way",
         "direction": "-x", "surface": "R3", "class": "M3"},
        {"id": "verge-north", "kind": "verge", "width": 1.5},
    ],
    "arrangements": [{
        "kind": "twin_central", "carriageway": "eastbound", "second_carriageway": "westbound",
        "arm": 2.0, "photometry": {"ldt": lantern}, "spacing": 33.0, "height": 12.0,
        "tilt": 5.0, "maintenance_factor": 0.8, "flux_factor": 2.5, "power_w": 42.0,
    }],
})

# 3. P-class residential street: illuminance classes only, low mounting, dimmed to 80 %.
#    Meets P4 on the street and both footways.
write("residential-p-class.json", {
    "name": "Residential street, P4",
    "profile": [
        {"id": "footway-south", "kind": "footway", "width": 1.5, "class": "P4"},
        {"id": "street", "kind": "carriageway", "width": 5.5, "lanes": 2, "surface": "R3", "class": "P4"},
        {"id": "footway-north", "kind": "footway", "width": 1.5, "class": "P4"},
    ],
    "rows": [{
        "photometry": {"ldt": lantern},
        "y": 1.5, "spacing": 25.0, "height": 6.0, "maintenance_factor": 0.85,
        "flux_factor": 0.8, "power_w": 42.0,
    }],
    "rules": {"ti": {"enabled": False}},
})
