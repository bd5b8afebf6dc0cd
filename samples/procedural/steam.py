"""A steam-like particle cloud: particles leave a small disc upward with some
spread, buoyancy slightly beats gravity, air drag slows them, and they grow as
they rise and fade from white to grey. Writes one PLY point cloud per frame
and the metaball solid of the last frame, meshed (closed, manifold).

Usage: python samples/procedural/steam.py [output_folder] [frames]
       (default: ./steam, 48 frames at 24 per second)
Returns (system, mesh, report) so that tests can check the result.
"""

import sys
from pathlib import Path

import libgeom as lg


def steam(seed=1):
    return lg.ParticleSystem(
        emitter="disc", radius=0.05, normal=[0, 0, 1],
        births=4, births_variance=2,
        direction=[0, 0, 1], direction_variance=0.45,
        speed=0.6, speed_variance=0.15,
        size=0.012, size_variance=0.004, size_growth=0.035,
        color=[0.95, 0.95, 0.97], color_variance=[0.03, 0.03, 0.03],
        lifetime=1.6, lifetime_variance=0.4,
        gravity=[0, 0, -9.81], accelerations=[[0, 0, 10.3], [0.08, 0, 0]],  # buoyancy, a light breeze
        drag=1.2, max_distance=2.0, seed=seed)


def main(folder="steam", frames=48, cell=0.006, with_picture=True):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    ps = steam()
    dt = 1 / 24
    for frame in range(frames):
        ps.step(dt=dt)
        ps.write_ply(str(folder / f"steam_{frame:04d}.ply"))
    mesh = lg.mesh(ps.solid(), cell=cell)
    report = mesh.check()
    mesh.save(str(folder / "steam_last.stl"))
    print(f"{frames} frames, {len(ps)} live particles; metaballs: {report.summary()}")
    if with_picture and hasattr(lg, "render"):
        lg.save_image(lg.render(mesh, width=480, height=640, view="front"), str(folder / "procedural_steam.png"))
    return ps, mesh, report


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else "steam", int(args[1]) if len(args) > 1 else 48)
