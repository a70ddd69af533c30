"""The world of one run as an MJCF scene, composed with ``dm_control.mjcf``.

:func:`build_arena` attaches the TH-B050R hull (``models/th_b050r/auv.xml``, unchanged) into
an arena sized to the charted region (world metres = MuJoCo metres, ENU: x east, y north,
z up; the hull floats at z = 0 on its planar joints):

* a translucent sea surface (z = :data:`SURFACE_Z`) and an opaque floor (z = :data:`FLOOR_Z`);
* land and cages from the chart as boxes ``land_n`` from the floor to :data:`LAND_TOP_Z`,
  covering exactly the chart's land cells (:func:`land_rectangles`);
* the scenario's static no-fly zones as magenta cylinders;
* the obstacles as mocap bodies ``obstacle_k`` (a cylinder of the obstacle's radius), the vortex
  cores as translucent mocap discs ``vortex_k`` (radius δ, updated as δ varies; blue for
  counter-clockwise Γ > 0, orange for clockwise);
* the plan in force as :data:`N_PLAN_SITES` sites ``plan_k`` spread along it (in the top
  views' group, see below), the start and the goal as sites;
* cameras ``top`` (orthographic, north-up, the whole region; fovy is its vertical extent in
  metres, sized for the aspect ratio given) and ``chase`` (behind and above the hull, fixed in
  its body, so it turns with the heading).

A hull of 1.6 m spans under a pixel of a top view of a 500-1500 m region, so the hull body also
carries a *marker* (geom group :data:`MARKER_GROUP`, an ellipsoid of a 60th of the region
pointing along the hull's x axis; obstacles get the same treatment). Group 3 is hidden by
MuJoCo's default visual options: :func:`top_view_option` turns it on (geoms and sites) for
top views; the chase view shows the true hull. None of these geoms collide (contype 0): the
hull's dynamics stay the testbed's own (:mod:`auvsim.vehicle`), the scene only shows them
(:mod:`auvsim.suite.physics`).
"""

from __future__ import annotations

import numpy as np

from auvsim.resources import models_dir

__all__ = [
    "FLOOR_Z",
    "HULL_MODEL",
    "LAND_TOP_Z",
    "MARKER_GROUP",
    "N_PLAN_SITES",
    "PARKED_Z",
    "SURFACE_Z",
    "build_arena",
    "land_rectangles",
    "frame_top_camera",
    "show_top_view_groups",
    "top_view_option",
]

SURFACE_Z = 0.3  # [m] just above the hull's crown (its radius is 0.095 m)
FLOOR_Z = -20.0  # [m] the floor, drawn flat (the testbed's sea has no depth)
LAND_TOP_Z = 5.0  # [m]
N_PLAN_SITES = 120
MARKER_GROUP = 3
LAND_GROUP = 1
#: The attached hull's model name: its joints and sites are named ``th_b050r/<name>``.
HULL_MODEL = "th_b050r"
TOP_EXTENT = "top_extent_m"
PARKED_Z = FLOOR_Z - 10.0  # below the opaque floor: out of every view
_NO_CONTACT = {"contype": 0, "conaffinity": 0}


def _hull_model():
    from dm_control import mjcf

    return mjcf.from_path(str(models_dir() / "th_b050r" / "auv.xml"))


def build_arena(world, static_zones=(), *, top_aspect: float = 4.0 / 3.0):
    """The MJCF scene of ``world`` (a :class:`auvsim.world.truth.TruthWorld`).

    Args:
        world: the truth world (chart, start, goal, obstacle radii, vortex track).
        static_zones: the scenario's static no-fly zones, items with ``x, y, radius`` [m].
        top_aspect: width / height of the top view the ``top`` camera is framed for.

    Returns:
        The ``mjcf.RootElement``; ``mjcf.Physics.from_mjcf_model`` compiles it.
    """
    from dm_control import mjcf

    (x0, y0), (x1, y1) = world.chart.bounds
    w, h = x1 - x0, y1 - y0
    span = max(w, h)
    root = mjcf.RootElement(model="auv_arena")
    root.option.timestep = 1.0  # the mission tick [s]: the scene is posed, never integrated
    root.option.gravity = (0.0, 0.0, 0.0)
    root.option.flag.contact = "disable"
    root.option.flag.constraint = "disable"
    root.size.nuserdata = 2  # the water velocity at the hull (east, north) [m/s]
    _add_sea(root, world.chart.bounds)
    _add_land(root, world.chart)
    for i, z in enumerate(static_zones):
        root.worldbody.add(
            "geom", name=f"static_zone_{i}", type="cylinder", size=(float(z.radius), 2.0),
            pos=(float(z.x), float(z.y), 0.0), rgba=(0.85, 0.2, 0.8, 0.55), **_NO_CONTACT,
        )  # fmt: skip
    _add_movers(root, world, marker_m=span / 60.0)
    _add_sites(root, world, site_m=span / 400.0)
    # MuJoCo's compiler caps fovy at 180 (degrees) even for an orthographic camera, whose fovy
    # is the vertical extent [m]: the extent travels as a custom numeric and
    # :func:`frame_top_camera` writes it into the compiled model.
    centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1), 2.0 * span)
    root.worldbody.add("camera", name="top", pos=centre, projection="orthographic", fovy=1)
    root.custom.add("numeric", name=TOP_EXTENT, data=[1.02 * max(h, w / float(top_aspect))])
    _attach_hull(root, span / 60.0)
    return root


def _add_sea(root, bounds) -> None:
    """Light, render quality, the sea floor and the translucent surface over the region."""
    (x0, y0), (x1, y1) = bounds
    w, h = x1 - x0, y1 - y0
    cx, cy, span = 0.5 * (x0 + x1), 0.5 * (y0 + y1), max(w, h)
    getattr(root.visual, "global").offwidth = 1920
    getattr(root.visual, "global").offheight = 1080
    root.visual.map.znear = 0.001  # a fraction of the extent: far top camera, near chase view
    root.visual.map.zfar = 5.0
    root.statistic.extent = span
    root.statistic.center = (cx, cy, 0.0)
    root.visual.headlight.ambient = (0.3, 0.3, 0.3)
    root.visual.headlight.diffuse = (0.25, 0.25, 0.25)
    root.visual.headlight.specular = (0.0, 0.0, 0.0)
    # A software renderer (EGL or OSMesa without a GPU) pays for every triangle and pixel: no
    # shadow pass, no multisampling (a quarter of the fill cost), coarse spheres and cylinders.
    root.visual.quality.shadowsize = 0
    root.visual.quality.offsamples = 0
    root.visual.quality.numslices = 16
    root.visual.quality.numstacks = 2
    wb = root.worldbody
    wb.add(
        "light", name="sun", pos=(cx, cy, 2.0 * span), dir=(0, 0, -1), directional=True,
        castshadow=False, diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0),
    )  # fmt: skip
    wb.add(
        "geom", name="sea_floor", type="box", size=(0.5 * w, 0.5 * h, 0.5),
        pos=(cx, cy, FLOOR_Z - 0.5), rgba=(0.08, 0.2, 0.3, 1), **_NO_CONTACT,
    )  # fmt: skip
    wb.add(
        "geom", name="sea_surface", type="box", size=(0.5 * w, 0.5 * h, 0.01),
        pos=(cx, cy, SURFACE_Z), rgba=(0.2, 0.45, 0.7, 0.25), **_NO_CONTACT,
    )  # fmt: skip


def _add_movers(root, world, marker_m: float) -> None:
    """Obstacles and vortex cores as mocap bodies, parked under the floor until posed."""
    wb = root.worldbody
    for k, r in enumerate(np.asarray(world.obstacle_radii, float)):
        body = wb.add("body", name=f"obstacle_{k}", mocap=True, pos=(0, 0, PARKED_Z))
        body.add("geom", type="cylinder", size=(r, 1.5), rgba=(0.9, 0.15, 0.1, 1), **_NO_CONTACT)
        body.add(
            "geom", type="cylinder", size=(max(r, 0.4 * marker_m), 0.2), pos=(0, 0, 2.0),
            rgba=(0.95, 0.1, 0.1, 1), group=MARKER_GROUP, **_NO_CONTACT,
        )  # fmt: skip
    for k in range(world.n_vortices):
        body = wb.add("body", name=f"vortex_{k}", mocap=True, pos=(0, 0, PARKED_Z))
        body.add(
            "geom", name=f"vortex_{k}_core", type="cylinder", size=(1.0, 0.05),
            pos=(0, 0, -0.5), rgba=(0.3, 0.6, 1.0, 0.35), **_NO_CONTACT,
        )  # fmt: skip


def _add_sites(root, world, site_m: float) -> None:
    """The plan's sites (top views only: from the chase camera they wall the view), start
    and goal."""
    wb = root.worldbody
    for k in range(N_PLAN_SITES):
        wb.add(
            "site", name=f"plan_{k}", type="box", size=(site_m, site_m, 0.5), group=MARKER_GROUP,
            pos=(0, 0, PARKED_Z), rgba=(0.1, 0.9, 0.3, 1),
        )  # fmt: skip
    for name, xy, rgba in (
        ("start", world.start, (1, 1, 1, 1)),
        ("goal", world.goal, (1, 1, 0, 1)),
    ):
        wb.add(
            "site", name=name, type="cylinder", size=(2.0 * site_m, 0.5),
            pos=(float(xy[0]), float(xy[1]), FLOOR_Z + 0.5), rgba=rgba,
        )  # fmt: skip


def land_rectangles(water: np.ndarray) -> np.ndarray:
    """Cover the land cells of a chart raster with rectangles -> (n, 4) [i0, j0, i1, j1).

    ``water[j, i]`` as :class:`planner.chart.grid.Chart`. Each row's runs of land cells are
    merged with the identical run of the row below when there is one, so a straight-edged cage
    or a smooth coast costs a few boxes instead of one per cell (the renderer's time goes with
    the triangles it draws). The rectangles cover exactly the land cells, without overlap.
    """
    land = ~np.asarray(water, bool)
    ny, nx = land.shape
    done: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (i0, i1) -> first row j0
    for j in range(ny + 1):
        runs: set[tuple[int, int]] = set()
        if j < ny:
            edges = np.flatnonzero(np.diff(np.concatenate(([0], land[j].view(np.int8), [0]))))
            runs = {(int(edges[k]), int(edges[k + 1])) for k in range(0, len(edges), 2)}
        for run in [r for r in open_runs if r not in runs]:
            done.append((run[0], open_runs.pop(run), run[1], j))
        for run in runs:
            open_runs.setdefault(run, j)
    return np.array(sorted(done), dtype=int).reshape(-1, 4)


def _add_land(root, chart) -> None:
    """Land and cages as boxes from :func:`land_rectangles` (from the floor to LAND_TOP_Z)."""
    res = float(chart.resolution_m)
    x0, y0 = chart.origin_xy
    half_z = 0.5 * (LAND_TOP_Z - FLOOR_Z)
    for n, (i0, j0, i1, j1) in enumerate(land_rectangles(chart.water)):
        root.worldbody.add(
            "geom", name=f"land_{n}", type="box",
            size=(0.5 * (i1 - i0) * res, 0.5 * (j1 - j0) * res, half_z),
            pos=(x0 + 0.5 * (i0 + i1) * res, y0 + 0.5 * (j0 + j1) * res, FLOOR_Z + half_z),
            rgba=(0.45, 0.55, 0.3, 1), group=LAND_GROUP, **_NO_CONTACT,
        )  # fmt: skip


def _attach_hull(root, marker_m: float) -> None:
    """The hull model, attached at the origin, with its top-view marker and the chase camera."""
    hull = _hull_model()
    body = hull.find("body", "hull")
    body.add(
        "geom", name="marker", type="ellipsoid", size=(marker_m, 0.35 * marker_m, 0.2),
        pos=(0, 0, 1.5), rgba=(1.0, 0.85, 0.1, 1), group=MARKER_GROUP,
        contype=0, conaffinity=0, density=0,
    )  # fmt: skip
    pitch = np.radians(25.0)  # looking forward and 25 deg down, at the hull from 14 m behind
    body.add(
        "camera", name="chase", pos=(-14.0, 0.0, 6.5), fovy=45,
        xyaxes=(0, -1, 0, np.sin(pitch), 0, np.cos(pitch)),
    )  # fmt: skip
    root.attach(hull)


def frame_top_camera(physics) -> None:
    """Give the compiled ``top`` camera its vertical extent [m] (see :func:`build_arena`)."""
    model = physics.model
    extent = model.numeric_data[model.numeric_adr[model.name2id(TOP_EXTENT, "numeric")]]
    model.cam_fovy[model.name2id("top", "camera")] = extent


def show_top_view_groups(option):
    """Turn on the top views' group (markers, plan sites) in a ``MjvOption`` (MuJoCo's or
    dm_control's); returns it."""
    option.geomgroup[MARKER_GROUP] = 1
    option.sitegroup[MARKER_GROUP] = 1
    return option


def top_view_option():
    """dm_control visual options for a top view (``physics.render(scene_option=...)``)."""
    from dm_control.mujoco import wrapper

    return show_top_view_groups(wrapper.MjvOption())
