"""Pressure of one ParaView frame of a free-surface run, as a PNG (development figure).

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install meshio matplotlib
    /tmp/venv/bin/python scripts/pressure_frame.py out/dam40/dam_break_000400.vtu out.png 42800

For a run with the default `output.units = "dimensionless"` (lengths in `L`, pressure in
`eta U / L`) and the reference velocity `U = sqrt(g L)`: the pressure divided by `Re` (third
argument, `summary.json`) is `p / (rho g L)`; the column's hydrostatic head is then 2.
Particles coloured by it, surface particles (`free_surface`) outlined.
"""
import sys

import matplotlib
import meshio

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

frame, png = sys.argv[1], sys.argv[2]
re = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
mesh = meshio.read(frame)
x = mesh.points[:, :2]
p = mesh.point_data["pressure"].ravel() / re
surface = mesh.point_data["free_surface"].ravel() > 0
fig, ax = plt.subplots(figsize=(12, 4.5))
dots = ax.scatter(x[:, 0], x[:, 1], c=p, s=6, cmap="viridis", vmin=0.0)
ax.scatter(x[surface, 0], x[surface, 1], s=10, facecolors="none", edgecolors="k", linewidths=0.4)
fig.colorbar(dots, label="p / (rho g L)")
ax.set_aspect("equal")
ax.set_xlabel("x / L")
ax.set_ylabel("y / L")
name = frame.split("/")[-1]
ax.set_title(f"{name}: p / (rho g L) from {p.min():.3f} to {p.max():.3f}")
fig.savefig(png, dpi=110, bbox_inches="tight")
