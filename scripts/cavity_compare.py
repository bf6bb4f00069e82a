#!/usr/bin/env python3
"""Maximum deviation of a cavity run's centre-line probes from Ghia, Ghia & Shin (1982).

usage: scripts/cavity_compare.py OUT_DIR [OUT_DIR ...]
Reads probe_u_vertical_centreline.csv and probe_v_horizontal_centreline.csv (last frame) of
each run folder and validation/cavity/ghia1982_*.csv; prints the max |deviation| over the 17 + 17
points (lid speeds) and writes OUT_DIR/ghia_comparison.csv.
"""
import csv, os, sys

HERE = os.path.dirname(os.path.abspath(__file__))
VALID = os.path.join(HERE, "..", "validation", "cavity")


def table(name):
    with open(os.path.join(VALID, name)) as f:
        rows = [l for l in f if not l.startswith("#")]
    return [tuple(map(float, r)) for r in list(csv.reader(rows))[1:]]


def last_frame(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    last = max(int(r["step"]) for r in rows)
    return [r for r in rows if int(r["step"]) == last], last


def main():
    ghia_u = table("ghia1982_re100_u_vertical_centreline.csv")
    ghia_v = table("ghia1982_re100_v_horizontal_centreline.csv")
    for out in sys.argv[1:]:
        pu, step = last_frame(os.path.join(out, "probe_u_vertical_centreline.csv"))
        pv, _ = last_frame(os.path.join(out, "probe_v_horizontal_centreline.csv"))
        du = [abs(float(r["u"]) - g[1]) for r, g in zip(pu, ghia_u)]
        dv = [abs(float(r["v"]) - g[1]) for r, g in zip(pv, ghia_v)]
        with open(os.path.join(out, "ghia_comparison.csv"), "w") as f:
            f.write("line,coordinate,isph,ghia,deviation\n")
            for r, g, d in zip(pu, ghia_u, du):
                f.write(f"u_x=0.5,{g[0]},{float(r['u'])},{g[1]},{d}\n")
            for r, g, d in zip(pv, ghia_v, dv):
                f.write(f"v_y=0.5,{g[0]},{float(r['v'])},{g[1]},{d}\n")
        print(f"{out}: step {step}: max |u - ghia| = {max(du):.4f}, max |v - ghia| = {max(dv):.4f}, "
              f"over all 34 points {max(du + dv):.4f}")


if __name__ == "__main__":
    main()
