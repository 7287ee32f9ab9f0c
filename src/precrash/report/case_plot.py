"""The picture of one case: a bird's-eye view above the time series that explain it.

:func:`plot_case` is the notebook entry point (it returns a matplotlib Figure);
:func:`story_figure` draws a :class:`~precrash.report.case_story.CaseStory`;
:func:`precrash.figure_files.save_figure` writes it (re-exported here for the CLI).

The bird's-eye view shows the source's scenery (roadside, road markings, intended courses),
the view obstructions, the recorded paths, the footprints of both participants at each key
moment (numbered, one colour per moment), the onboard sensor cone and the V2X range at the
first activation (else at the end), and the line of sight at each key moment with the point
where an obstruction blocks it. Beside it, the same scene zoomed on the conflict zone (both
footprints over the last :data:`ZOOM_LEAD_S` before the impact or standstill; the zoomed area is
the dashed box of the overview). Both views have a scale bar and an arrow to +y (north where
the source is geo-referenced); the legend names only what the fitted system has (no V2X range
for the AEB alone, no sensor cone for the V2X brake alone). Below: ego speed (recorded and simulated), commanded and
achieved deceleration, TTC and TTB per stage, and one band per trigger condition showing when
it held. The crash cause is the title.

The figure is built without pyplot (no global state, any backend).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.ticker import MaxNLocator

from ..figure_files import figure_bytes as figure_bytes
from ..figure_files import save_figure as save_figure
from ..geometry import rectangle_corners
from ..printable import printable
from .case_story import STAGE_SHORT, CaseStory, Moment, case_story

#: Face colour of view obstructions (opaque, drawn above the sensor cone and the V2X range);
#: their outline is thick so that a thin obstruction (a wall, a hedge) still shows.
OBSTRUCTION_COLOUR = "#a0826d"
OBSTRUCTION_EDGE = "#8c510a"
EGO_COLOUR = "#1f5fbf"
OPP_COLOUR = "#d95f02"
STAGE_COLOURS = {"pb": "#7b3294", "aeb": "#1b9e77"}
CONE_COLOUR = "#4daf4a"
V2X_COLOUR = "#984ea3"
BLOCKED_COLOUR = "#e41a1c"
#: Colours of the key moments in time order; impact and standstill have their own.
MOMENT_COLOURS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
ENDING_COLOURS = {"impact": "#d62728", "standstill": "#2b8a3e", "end": "#555555"}
#: Line styles of scenery polylines, by the start of their name (PCM table names).
SCENERY_STYLES: tuple[tuple[str, dict], ...] = (
    ("roadside", {"color": "#404040", "linewidth": 1.6, "linestyle": "-"}),
    ("marks_continuous", {"color": "#8a8a8a", "linewidth": 0.9, "linestyle": "-"}),
    ("marks_interrupted", {"color": "#8a8a8a", "linewidth": 0.9, "linestyle": (0, (4, 4))}),
    ("intended_course", {"color": "#6a8caf", "linewidth": 0.8, "linestyle": ":"}),
)
_DEFAULT_SCENERY_STYLE = {"color": "#9a9a9a", "linewidth": 0.8, "linestyle": "-"}
#: Bird's-eye view: margin around what it must hold, smallest span, and how long before the
#: first key moment the paths are held in view [m, m, s].
VIEW_MARGIN_M = 6.0
VIEW_MIN_SPAN_M = 30.0
VIEW_LEAD_S = 1.5
#: Zoomed view: how long before the last key moment the footprints are held in it, its margin
#: and its smallest span [s, m, m].
ZOOM_LEAD_S = 1.0
ZOOM_MARGIN_M = 2.5
ZOOM_MIN_SPAN_M = 12.0
#: Lengths a scale bar may have [m].
SCALE_STEPS_M = (1, 2, 5, 10, 20, 50, 100, 200)
#: Time between the drawn rays of a blocked line of sight [s].
BLOCKED_RAY_STEP_S = 0.25
#: TTC and TTB axis range [s]; values beyond are clipped by the axes.
TIME_AXIS_S = (-1.5, 6.0)
#: Most intervals between the ticks of an axis: bird's-eye views (both axes), the time axis, the
#: value axes of the time series. (Each tick costs as much to draw as a line of the picture.)
MAP_TICK_BINS = 5
TIME_TICK_BINS = 6
VALUE_TICK_BINS = 5


class ViewTicks(MaxNLocator):
    """Round tick locations (at most ``nbins`` + 1), only those inside the view.

    Matplotlib draws no tick outside the view, but it makes one (tick marks, grid line, two
    labels) for every location its locator gives, and the default gives one beyond each end.
    """

    def tick_values(self, vmin: float, vmax: float) -> list[float]:
        low, high = min(vmin, vmax), max(vmin, vmax)
        slack = 1e-10 * (high - low)  # as matplotlib's own test of a tick being in view
        return [float(t) for t in super().tick_values(vmin, vmax) if low - slack <= t <= high + slack]


def scenery_style(name: str) -> dict:
    """Matplotlib line properties of a scenery polyline set by its name."""
    for prefix, style in SCENERY_STYLES:
        if name.startswith(prefix):
            return style
    return _DEFAULT_SCENERY_STYLE


def moment_groups(story: CaseStory) -> list[tuple[int, list[Moment], str]]:
    """Key moments grouped by signal index: (index k, moments at k, colour), in time order."""
    groups: list[tuple[int, list[Moment]]] = []
    for moment in story.moments:
        if groups and groups[-1][0] == moment.k:
            groups[-1][1].append(moment)
        else:
            groups.append((moment.k, [moment]))
    palette = iter(MOMENT_COLOURS * 2)
    out = []
    for k, moments in groups:
        ending = next((m.key for m in moments if m.key in ENDING_COLOURS), None)
        out.append((k, moments, ENDING_COLOURS[ending] if ending else next(palette)))
    return out


def view_limits(story: CaseStory) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the bird's-eye view [m].

    It holds both participants from :data:`VIEW_LEAD_S` before the first key moment to the
    last (impact, standstill or the end of the run), and the points where the line of sight is blocked at the key moments,
    plus :data:`VIEW_MARGIN_M`; each side spans at least :data:`VIEW_MIN_SPAN_M`. The earlier
    approach leaves the view at its edge.
    """
    sig = story.signals
    t = sig["t"]
    first = story.moments[0].t if story.moments else float(t[0])
    last = story.moments[-1].t if story.moments else float(t[-1])
    shown = (t >= first - VIEW_LEAD_S - 1e-9) & (t <= last + 1e-9)
    xs = [sig["ego_x"][shown], sig["opp_x"][shown]]
    ys = [sig["ego_y"][shown], sig["opp_y"][shown]]
    for moment in story.moments:
        block = story.sensors.block_point[moment.k]
        if np.all(np.isfinite(block)):
            xs.append(block[:1])
            ys.append(block[1:])
    limits = []
    for values in (np.concatenate(xs), np.concatenate(ys)):
        low, high = float(values.min()) - VIEW_MARGIN_M, float(values.max()) + VIEW_MARGIN_M
        grow = max(0.0, VIEW_MIN_SPAN_M - (high - low)) / 2.0
        limits += [low - grow, high + grow]
    return limits[0], limits[1], limits[2], limits[3]


def cone_outline(apex: np.ndarray, heading: float, fov_deg: float, range_m: float, points: int = 48) -> np.ndarray:
    """Polygon (k, 2) of a sensor cone: apex, opening angle [deg] around the heading [rad], range [m]."""
    half = math.radians(min(fov_deg, 359.9)) / 2.0
    angles = heading + np.linspace(-half, half, points)
    arc = apex + range_m * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.vstack([apex, arc])


def true_intervals(t: np.ndarray, mask: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """(start, width) of each run of True in ``mask``, each sample covering [t, t + dt)."""
    mask = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(float(t[a]), float(t[b - 1] - t[a] + dt)) for a, b in zip(starts, stops)]


def condition_rows(story: CaseStory) -> list[tuple[str, str, np.ndarray]]:
    """(label, colour, mask) per band: the sensors in use, then each stage's trigger conditions."""
    sig = story.signals
    rows = []
    if story.onboard_in_use:
        rows.append(("onboard: sight clear", CONE_COLOUR, ~story.sensors.blocked))
        rows.append(("onboard: visible", CONE_COLOUR, sig["visible_onboard"]))
    if story.v2x_in_use:
        rows.append(("V2X: receiving", V2X_COLOUR, sig["visible_v2x"]))  # in range (and, with the channel options, delivered)
    for stage in story.stages:
        colour = STAGE_COLOURS[stage]
        name = STAGE_SHORT[stage]
        sensor = "V2X" if stage == "pb" else "onboard"
        rows.append((f"{name}: detected ({sensor})", colour, sig[f"{stage}_known"]))
        rows.append((f"{name}: crash predicted", colour, sig[f"{stage}_predicted"]))
        rows.append((f"{name}: TTC \u2264 {getattr(story.config, stage).ttc_threshold_s:g} s", colour, sig[f"{stage}_ttc_ok"]))
        rows.append((f"{name}: TTB \u2264 0", colour, sig[f"{stage}_ttb_ok"]))
        rows.append((f"{name}: ego a \u2264 {getattr(story.config, stage).ego_accel_threshold_mps2:g} m/s\u00b2", colour, sig[f"{stage}_accel_ok"]))
        if getattr(story.config, stage).use_tte:
            rows.append((f"{name}: no time to evade", colour, sig[f"{stage}_no_evade"]))
        rows.append((f"{name}: active", colour, sig[f"{stage}_active"]))
    return rows


def _draw_scenery(ax, story: CaseStory) -> None:
    """The source's polylines (one collection per style) and the view obstructions."""
    for name, lines in story.scenery.items():
        style = scenery_style(name)
        segments = [np.asarray(line, dtype=float) for line in lines]
        if segments:
            ax.add_collection(LineCollection(segments, colors=style["color"], linewidths=style["linewidth"], linestyles=[style["linestyle"]],
                                             capstyle="projecting", joinstyle="round", zorder=1), autolim=False)
    if story.obstructions:
        ax.add_collection(PolyCollection([np.asarray(p, dtype=float) for p in story.obstructions], closed=True, facecolors=OBSTRUCTION_COLOUR,
                                         edgecolors=OBSTRUCTION_EDGE, linewidths=2.0, joinstyle="round", zorder=3), autolim=False)


def _draw_ranges(ax, story: CaseStory) -> None:
    """The onboard cone and the V2X range at the focus moment (below the obstructions)."""
    if not story.moments:
        return
    focus = story.moments[story.focus]
    k = focus.k
    when = f"at {focus.label} ({focus.t:.2f} s)"
    if story.onboard_in_use:
        cone = cone_outline(story.sensors.mount[k], float(story.signals["ego_psi"][k]), story.config.onboard.fov_deg, story.config.onboard.range_m)
        ax.add_patch(Polygon(cone, closed=True, facecolor=CONE_COLOUR, alpha=0.13, edgecolor=CONE_COLOUR, linewidth=0.8, zorder=2, label=f"onboard cone {when}"))
    if story.v2x_in_use:
        ax.add_patch(Circle(story.sensors.ego_antenna[k], story.config.v2x.range_m, fill=False, edgecolor=V2X_COLOUR, linestyle="--", linewidth=1.0, zorder=2, label=f"V2X range {when}"))


def _draw_paths(ax, story: CaseStory) -> None:
    sig = story.signals
    recorded = story.recorded_path
    ax.plot(recorded[:, 0], recorded[:, 1], color=EGO_COLOUR, linewidth=0.9, linestyle=":", zorder=4, label="ego path (recorded)")
    ax.plot(sig["ego_x"], sig["ego_y"], color=EGO_COLOUR, linewidth=1.4, zorder=4, label="ego path (simulated)")
    ax.plot(sig["opp_x"], sig["opp_y"], color=OPP_COLOUR, linewidth=1.4, zorder=4, label=f"opponent path ({story.opp_kind})")
    for who, colour in (("ego", EGO_COLOUR), ("opp", OPP_COLOUR)):  # where they start
        ax.plot([sig[f"{who}_x"][0]], [sig[f"{who}_y"][0]], marker="o", color=colour, markersize=4, zorder=4)


def _draw_blocked_rays(ax, story: CaseStory) -> None:
    """While an obstruction blocks the sight: the ray from the mount point to where it is blocked."""
    blocked = np.flatnonzero(story.sensors.blocked)
    if not (story.onboard_in_use and blocked.size):
        return
    step = max(1, int(round(BLOCKED_RAY_STEP_S / story.config.plant.dt_s)))
    rays = blocked[(blocked - blocked[0]) % step == 0]
    mounts, points = story.sensors.mount[rays], story.sensors.block_point[rays]
    ax.add_collection(LineCollection(list(np.stack([mounts, points], axis=1)), colors=BLOCKED_COLOUR, linewidths=0.6, alpha=0.45,
                                     capstyle="projecting", zorder=6), autolim=False)
    ax.plot(points[:, 0], points[:, 1], linestyle="none", marker="o", markersize=2.5, color=BLOCKED_COLOUR, zorder=6,
            label=f"sight while blocked, every {BLOCKED_RAY_STEP_S:g} s")


def _draw_moments(ax, story: CaseStory, groups) -> None:
    """Both footprints and the line of sight at each key moment, numbered.

    Each kind of element is one collection over the moments (cheaper to draw than an artist per
    footprint): the tinted fills, above them the outlines (the opponent's dashed), then the thick
    front edges (so that the heading reads at a glance), then the lines of sight.
    """
    sig = story.signals
    sensors = story.sensors
    corners, colours, dashes = [], [], []
    sight, sight_colours, sight_styles, blocks = [], [], [], []
    for k, _, colour in groups:
        for who, size, dashed in (("ego", story.ego_size, False), ("opp", story.opp_size, True)):
            corners.append(np.asarray(rectangle_corners(sig[f"{who}_x"][k], sig[f"{who}_y"][k], sig[f"{who}_psi"][k], size[0], size[1]), dtype=float))
            colours.append(colour)
            dashes.append("--" if dashed else "-")
        if story.onboard_in_use:
            sight.append([sensors.mount[k], sensors.target[k]])
            sight_colours.append(colour)
            sight_styles.append((0, (2, 2)) if sensors.blocked[k] else "-")
            if np.all(np.isfinite(sensors.block_point[k])):
                blocks.append(sensors.block_point[k])
    if corners:
        fills = [to_rgba(colour, 0.28) for colour in colours]
        ax.add_collection(PolyCollection(corners, closed=True, facecolors=fills, edgecolors="none", zorder=5), autolim=False)
        ax.add_collection(PolyCollection(corners, closed=True, facecolors="none", edgecolors=colours, linewidths=1.3, linestyles=dashes,
                                         zorder=5.1), autolim=False)
        fronts = [c[[0, 3]] for c in corners]
        ax.add_collection(LineCollection(fronts, colors=colours, linewidths=2.6, capstyle="butt", zorder=5.2), autolim=False)
    if sight:
        ax.add_collection(LineCollection(sight, colors=sight_colours, linewidths=0.9, linestyles=sight_styles, capstyle="projecting",
                                         zorder=6), autolim=False)
    if blocks:
        points = np.asarray(blocks, dtype=float)
        ax.plot(points[:, 0], points[:, 1], linestyle="none", marker="X", color=BLOCKED_COLOUR, markersize=7, markeredgecolor="white",
                markeredgewidth=0.6, zorder=7)
    for number, (k, _, colour) in enumerate(groups, start=1):
        for who in ("ego", "opp"):
            ax.annotate(str(number), (sig[f"{who}_x"][k], sig[f"{who}_y"][k]), ha="center", va="center", fontsize=7, fontweight="bold", color=colour, zorder=8)


def _legend(ax, story: CaseStory, groups) -> None:
    handles, labels = ax.get_legend_handles_labels()
    for number, (_, moments, colour) in enumerate(groups, start=1):
        handles.append(Patch(facecolor=colour, alpha=0.6, edgecolor=colour))
        labels.append(f"{number}  {moments[0].t:.2f} s  {' = '.join(m.label for m in moments)}")
    if story.obstructions:
        handles.append(Patch(facecolor=OBSTRUCTION_COLOUR, edgecolor=OBSTRUCTION_EDGE, linewidth=2.0))
        labels.append("view obstruction")
    if story.onboard_in_use and any(story.sensors.blocked[k] for k, _, _ in groups):
        handles.append(Line2D([], [], marker="X", linestyle="none", color=BLOCKED_COLOUR, markeredgecolor="white"))
        labels.append("line of sight blocked here (at a key moment)")
    handles.append(Line2D([], [], color="black", linewidth=2.6))
    labels.append("front edge; opponent dashed")
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False, borderaxespad=0.0)


def zoom_limits(story: CaseStory) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the zoomed view [m]: both footprints over the last
    :data:`ZOOM_LEAD_S` before the last key moment, plus :data:`ZOOM_MARGIN_M`, each side at
    least :data:`ZOOM_MIN_SPAN_M`."""
    sig = story.signals
    t = sig["t"]
    last = story.moments[-1].t if story.moments else float(t[-1])
    shown = np.flatnonzero((t >= last - ZOOM_LEAD_S - 1e-9) & (t <= last + 1e-9))
    if shown.size == 0:
        shown = np.array([len(t) - 1])
    corners = []
    for who, size in (("ego", story.ego_size), ("opp", story.opp_size)):
        for k in shown[:: max(1, shown.size // 10)].tolist() + [int(shown[-1])]:
            corners.append(rectangle_corners(sig[f"{who}_x"][k], sig[f"{who}_y"][k], sig[f"{who}_psi"][k], size[0], size[1]))
    points = np.concatenate([np.asarray(c).reshape(-1, 2) for c in corners])
    limits = []
    for values in (points[:, 0], points[:, 1]):
        low, high = float(values.min()) - ZOOM_MARGIN_M, float(values.max()) + ZOOM_MARGIN_M
        grow = max(0.0, ZOOM_MIN_SPAN_M - (high - low)) / 2.0
        limits += [low - grow, high + grow]
    x_low, x_high, y_low, y_high = limits
    return x_low, x_high, y_low, y_high


def scale_length(span_m: float) -> float:
    """A round scale-bar length [m] of about a fifth of ``span_m``."""
    target = span_m / 5.0
    return float(min(SCALE_STEPS_M, key=lambda step: abs(math.log(step / target))))


def _scale_and_north(ax, span_m: float) -> None:
    """A scale bar (lower left) and an arrow to +y (upper right) on a bird's-eye view."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    length = scale_length(span_m)
    bar = AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower left", pad=0.4, borderpad=0.5, sep=3,
                          frameon=True, size_vertical=0, fontproperties={"size": 7})
    bar.patch.set_alpha(0.8)
    bar.set_zorder(9)
    ax.add_artist(bar)
    ax.annotate("N", xy=(0.95, 0.97), xytext=(0.95, 0.84), xycoords="axes fraction", textcoords="axes fraction",
                ha="center", va="top", fontsize=8, fontweight="bold", zorder=9,
                arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 1.2})


def _set_view(ax, limits) -> None:
    # the view is what it must hold plus a margin (not the 120 m cone): the data limits say so,
    # and the equal aspect widens whichever range the axes box needs
    xmin, xmax, ymin, ymax = limits
    ax.dataLim.set_points(np.array([[xmin, ymin], [xmax, ymax]]))
    ax.set_aspect("equal", adjustable="datalim")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(ViewTicks(MAP_TICK_BINS, steps=[1, 2, 5, 10], min_n_ticks=3))
    ax.margins(0.0)
    ax.autoscale_view()


def _draw_scene(ax, story: CaseStory, groups) -> None:
    _draw_scenery(ax, story)
    _draw_ranges(ax, story)
    _draw_paths(ax, story)
    _draw_blocked_rays(ax, story)
    _draw_moments(ax, story, groups)


def draw_birds_eye(ax, story: CaseStory, zoom_ax=None) -> None:
    """The bird's-eye view of ``story`` on ``ax``, and its zoom on the conflict zone on
    ``zoom_ax`` when given (see the module docstring); the legend goes to the right of the last."""
    groups = moment_groups(story)
    _draw_scene(ax, story, groups)
    limits = view_limits(story)
    _set_view(ax, limits)
    _scale_and_north(ax, limits[1] - limits[0])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    # y given: the title stays at the top of the axes (where matplotlib would put it: no tick
    # labels on top) without matplotlib measuring every tick label to check at each draw
    ax.set_title("\n".join([story.configuration_line] + [story.stage_line(stage) for stage in story.stages]), fontsize=8.5, y=1.0)
    if zoom_ax is None:
        _legend(ax, story, groups)
        return
    zoom = zoom_limits(story)
    ax.add_patch(Rectangle((zoom[0], zoom[2]), zoom[1] - zoom[0], zoom[3] - zoom[2], fill=False, edgecolor="black",
                           linestyle="--", linewidth=0.8, zorder=9))
    _draw_scene(zoom_ax, story, groups)
    _set_view(zoom_ax, zoom)
    _scale_and_north(zoom_ax, zoom[1] - zoom[0])
    zoom_ax.set_xlabel("x [m]")
    zoom_ax.set_title("conflict zone (dashed box on the left)", fontsize=8.5, y=1.0)
    _legend(zoom_ax, story, groups)


def _mark_moments(ax, story: CaseStory) -> None:
    """A dashed vertical line at each key moment, across the whole panel (one collection)."""
    groups = moment_groups(story)
    if groups:
        ax.vlines([moments[0].t for _, moments, _ in groups], 0.0, 1.0, transform=ax.get_xaxis_transform(),
                  colors=[colour for _, _, colour in groups], linewidths=0.9, linestyles="--", zorder=0.5)


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float).copy()
    values[~np.isfinite(values)] = np.nan
    return values


def _speed_panel(ax, story: CaseStory) -> None:
    sig = story.signals
    ax.plot(story.recorded_t, story.recorded_v * 3.6, color="#777777", linestyle="--", linewidth=1.1, label="recorded")
    ax.plot(sig["t"], sig["ego_v"] * 3.6, color=EGO_COLOUR, linewidth=1.4, label="simulated")
    ax.plot(sig["t"], sig["opp_v"] * 3.6, color=OPP_COLOUR, linewidth=0.9, alpha=0.8, label="opponent")
    ax.set_ylabel("speed\n[km/h]")
    ax.set_ylim(bottom=0.0)


def _decel_panel(ax, story: CaseStory) -> None:
    sig = story.signals
    ax.plot(sig["t"], _finite(sig["command"]), color="black", linestyle="--", linewidth=1.0, label="command")
    ax.plot(sig["t"], _finite(sig["decel"]), color=EGO_COLOUR, linewidth=1.4, label="achieved")
    ax.axhline(story.mu * story.config.plant.g_mps2, color=OBSTRUCTION_COLOUR, linestyle=":", linewidth=1.0, label="\u03bc g")
    ax.set_ylabel("deceleration\n[m/s\u00b2]")
    top = max(getattr(story.config, s).max_decel_mps2 for s in story.stages)
    ax.set_ylim(-0.3, max(top, min(story.mu * story.config.plant.g_mps2, 12.0)) * 1.1)


def _ttc_ttb_panel(ax, story: CaseStory) -> None:
    sig = story.signals
    # TTC is the same for both stages (it does not depend on the stage's plan)
    ax.plot(sig["t"], _finite(sig[f"{story.stages[0]}_ttc"]), color="black", linewidth=1.2, label="TTC")
    for stage in story.stages:
        colour = STAGE_COLOURS[stage]
        name = STAGE_SHORT[stage]
        ax.plot(sig["t"], _finite(sig[f"{stage}_ttb"]), color=colour, linewidth=1.2, label=f"TTB {name}")
        ax.axhline(getattr(story.config, stage).ttc_threshold_s, color=colour, linestyle=":", linewidth=1.0, label=f"TTC threshold {name}")
    ax.axhline(0.0, color="#999999", linewidth=0.6)
    ax.set_ylim(*TIME_AXIS_S)
    ax.set_ylabel("TTC, TTB\n[s]")


def _bands_panel(ax, story: CaseStory) -> None:
    rows = condition_rows(story)
    t = story.signals["t"]
    ax.grid(axis="x", color="#dddddd", linewidth=0.5)
    bars, colours = [], []
    for row, (_, colour, mask) in enumerate(rows):
        for start, width in true_intervals(t, mask, story.config.plant.dt_s):
            bars.append([(start, row - 0.38), (start + width, row - 0.38), (start + width, row + 0.38), (start, row + 0.38)])
            colours.append(colour)
    # every band's bars in one collection, as broken_barh would draw each row
    ax.add_collection(PolyCollection(bars, closed=True, facecolors=colours, edgecolors="none", alpha=0.75), autolim=False)
    ax.set_yticks(range(len(rows)), [label for label, _, _ in rows], fontsize=7)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    for stage in story.stages:
        t_star = story.summaries[stage]["t_star_s"]
        if math.isfinite(t_star):
            ax.axvline(t_star, color=STAGE_COLOURS[stage], linewidth=1.4)


def time_series_panels(story: CaseStory) -> list[tuple[str, float]]:
    """(panel name, height [in]) of the time series that ``story`` has, top to bottom."""
    panels = [("speed", 1.5)]
    if story.stages:
        panels += [("decel", 1.5), ("ttc_ttb", 1.6)]
    rows = len(condition_rows(story))
    if rows:
        panels.append(("bands", 0.2 * rows + 0.3))
    return panels


_PANELS = {"speed": _speed_panel, "decel": _decel_panel, "ttc_ttb": _ttc_ttb_panel, "bands": _bands_panel}


def draw_time_series(axes, story: CaseStory) -> None:
    """The panels of :func:`time_series_panels` on shared-x axes, with the key moments marked."""
    t = story.signals["t"]
    dt = story.config.plant.dt_s
    names = [name for name, _ in time_series_panels(story)]
    axes[0].xaxis.set_major_locator(ViewTicks(TIME_TICK_BINS, steps=[1, 2, 5, 10]))  # shared by all panels
    for ax, name in zip(axes, names):
        # tick settings first, while each axis has one tick (the others are made as copies of it)
        if ax is not axes[-1]:
            ax.tick_params(labelbottom=False)
        if name != "bands":  # the bands' ticks are their labels
            ax.yaxis.set_major_locator(ViewTicks(VALUE_TICK_BINS, steps=[1, 2, 2.5, 5, 10]))
            ax.grid(color="#eeeeee", linewidth=0.5)
        _PANELS[name](ax, story)
        _mark_moments(ax, story)
        ax.set_xlim(float(t[0]), float(t[-1]) + dt)
        if name != "bands":
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False, borderaxespad=0.0)
    axes[-1].set_xlabel("time [s]")


#: Height of the bird's-eye row [in] and the gaps of a case picture's fixed layout [in]: around the
#: figure, between the maps (besides the zoom's tick labels), between the time-series panels.
MAPS_HEIGHT_IN = 5.4
_EDGE_IN = 0.1
_MAPS_GAP_IN = 0.25
_PANEL_GAP_IN = 0.12
#: Points per inch.
_PT = 72.0
#: Text drawn at the picture's resolution is up to a few per cent wider than its outline measures.
_HINTING = 1.06


@functools.lru_cache(maxsize=4096)
def _line_width_pt(line: str, size_pt: float, weight: str) -> float:
    """Width [pt] of one line of text drawn at ``size_pt`` (the outline's, times :data:`_HINTING`).

    Kept for the process: tick labels, legend entries and band labels recur from picture to picture.
    """
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    prop = FontProperties(size=size_pt, weight=weight)
    return text_to_path.get_text_width_height_descent(line.replace("$", ""), prop, ismath=False)[0] * _HINTING


def _text_extent_in(texts, size_pt: float, weight: str = "normal") -> tuple[float, float]:
    """(widest line, height) [in] of the texts drawn at ``size_pt`` (the lines of each stacked)."""
    widest, tallest = 0.0, 0.0
    for text in texts:
        lines = str(text).split("\n") if text else []
        for line in lines:
            if line.strip():
                widest = max(widest, _line_width_pt(line, float(size_pt), weight))
        tallest = max(tallest, len(lines) * size_pt * 1.2)
    return widest / _PT, tallest / _PT


def _left_extent_in(ax) -> float:
    """What an axes needs left of its box [in]: its y tick labels, ticks and y label."""
    ticks = ax.yaxis.get_majorticklabels() if ax.yaxis.get_tick_params()["labelleft"] else []
    labels = [t.get_text() for t in ticks]
    size = ticks[0].get_fontsize() if ticks else 10.0
    width, _ = _text_extent_in(labels, size)
    label = ax.get_ylabel()
    _, label_height = _text_extent_in([label], ax.yaxis.label.get_fontsize()) if label else (0.0, 0.0)
    ticks = (ax.yaxis.majorTicks[0].get_tick_padding() + ax.yaxis.majorTicks[0].get_pad()) / _PT if ax.yaxis.majorTicks else 0.1
    return width + ticks + (label_height + ax.yaxis.labelpad / _PT if label else 0.0)


def _legend_width_in(ax) -> float:
    """Width [in] of the legend right of an axes (``bbox_to_anchor`` 1.01), 0 without one."""
    legend = ax.get_legend()
    if legend is None:
        return 0.0
    size = legend.texts[0].get_fontsize() if legend.texts else 7.5
    width, _ = _text_extent_in([t.get_text() for t in legend.texts], size)
    return width + size * (legend.handlelength + legend.handletextpad + 2 * legend.borderpad) / _PT


def _bottom_extent_in(ax) -> float:
    """What an axes with x tick labels and an x label needs below its box [in]."""
    labels = ax.xaxis.get_majorticklabels()
    _, ticks = _text_extent_in(["0"], labels[0].get_fontsize() if labels else 10.0)
    _, label = _text_extent_in([ax.get_xlabel() or " "], ax.xaxis.label.get_fontsize())
    return ticks + label + (7.0 + ax.xaxis.labelpad) / _PT


def _lay_out(figure: Figure, maps, panels, birds_eye, zoom, series, suptitle_text) -> None:
    """Place the gridspecs of a case picture: margins measured from its texts (tick labels, axis
    labels, titles, legends), so that nothing is cut and the left edges line up; the same
    arrangement a layout engine would find, without drawing the figure twice more to find it."""
    width, height = figure.get_size_inches()
    left = _EDGE_IN + max(_left_extent_in(ax) for ax in [birds_eye, *series])
    right = _EDGE_IN + 0.01 * width + max(_legend_width_in(ax) for ax in [zoom, *series])
    _, suptitle = _text_extent_in([suptitle_text.get_text()], 13, "bold")
    _, titles = _text_extent_in([birds_eye.get_title(), zoom.get_title()], 8.5)
    top = _EDGE_IN + suptitle + 0.1 + titles + 0.1
    maps_bottom_gap = _bottom_extent_in(birds_eye) + 0.1
    bottom = _EDGE_IN + _bottom_extent_in(series[-1])
    inner = height - top - bottom - maps_bottom_gap - _PANEL_GAP_IN * (len(series) - 1)
    panel_heights = [h for h in panels.get_height_ratios()]
    maps_height = inner * MAPS_HEIGHT_IN / (MAPS_HEIGHT_IN + sum(panel_heights))
    maps_bottom = height - top - maps_height
    gap = _MAPS_GAP_IN + _left_extent_in(zoom)
    # the overview's title is centred on it: where it is wider, the left margin makes room for it
    # (left - edge = (title - share * (width - right - gap - left)) / 2, share: the overview's part of the maps' width)
    title_width, _ = _text_extent_in([birds_eye.get_title()], 8.5)
    share = 1.25 / 2.25
    left = max(left, (title_width - share * (width - right - gap) + 2 * _EDGE_IN) / (2 - share))
    axes_width = width - left - right
    maps.update(left=left / width, right=1 - right / width, top=1 - top / height, bottom=maps_bottom / height,
                wspace=gap / ((axes_width - gap) / 2))
    series_top = maps_bottom - maps_bottom_gap
    average = (series_top - bottom - _PANEL_GAP_IN * (len(series) - 1)) / len(series)
    panels.update(left=left / width, right=1 - right / width, top=series_top / height, bottom=bottom / height,
                  hspace=_PANEL_GAP_IN / average if len(series) > 1 else 0.0)
    for ax in figure.axes:  # GridSpec.update moves the axes of pyplot's figures only
        spec = ax.get_subplotspec()
        assert spec is not None  # every axes of the picture is on one of its two gridspecs
        ax.set_position(spec.get_position(figure))
    suptitle_text.set_y(1 - _EDGE_IN / height)


def story_figure(story: CaseStory, *, width_in: float = 12.0) -> Figure:
    """The full picture of a :class:`CaseStory` as a matplotlib Figure (laid out by :func:`_lay_out`)."""
    heights = [height for _, height in time_series_panels(story)]
    figure = Figure(figsize=(width_in, MAPS_HEIGHT_IN + sum(heights) + 0.9))
    maps = figure.add_gridspec(1, 2, width_ratios=[1.25, 1.0])
    panels = figure.add_gridspec(len(heights), 1, height_ratios=heights)
    birds_eye, zoom = figure.add_subplot(maps[0]), figure.add_subplot(maps[1])
    first = figure.add_subplot(panels[0])
    series = [first, *(figure.add_subplot(panels[r], sharex=first) for r in range(1, len(heights)))]
    draw_birds_eye(birds_eye, story, zoom)
    draw_time_series(series, story)
    title = figure.suptitle(literal_text(story.headline), fontsize=13, fontweight="bold", va="top")
    _lay_out(figure, maps, panels, birds_eye, zoom, series, title)
    return figure


def literal_text(text: str) -> str:
    """``text`` drawn as it is by matplotlib: ``$`` escaped, so that a case id such as
    ``x$\\foo$`` is not parsed as mathtext (which would fail or draw something else), and
    control characters written as escapes (``\\x1b``: no glyph, and not allowed in an SVG)."""
    return printable(text, lines=True).replace("$", r"\$")


def plot_case(
    cases,
    case_id: str,
    system: str = "two-stage",
    sensor_set: str = "1R1V",
    *,
    v2x_ttc_s: float | None = None,
    friction_known: bool | None = None,
    tte: bool | None = None,
    config=None,
    **parameters,
) -> Figure:
    """The picture of one case re-simulated with a braking system, as a matplotlib Figure.

    Args:
        cases: a source (``"default"``, a PCM database, ...) or a :class:`~precrash.cases.caseset.CaseSet`.
        case_id: the case to draw.
        system, sensor_set, v2x_ttc_s, friction_known, tte, **parameters: the configuration,
            as in :func:`precrash.simulate`; or pass a ready ``config`` (then these are ignored).

    Example (in a notebook)::

        import precrash
        precrash.plot_case("default", "SYN0005", system="aeb")
    """
    story = story_of(cases, case_id, system, sensor_set, v2x_ttc_s=v2x_ttc_s, friction_known=friction_known, tte=tte, config=config, **parameters)
    return story_figure(story)


def story_of(cases, case_id: str, system: str = "two-stage", sensor_set: str = "1R1V", *, config=None, **options) -> CaseStory:
    """A :class:`CaseStory` from any case source and either a configuration or its options."""
    from ..cases.caseset import CaseSet
    from ..cases.sources import load_cases
    from ..systems.brakes import configure

    if config is None:
        config = configure(system, sensor_set, **options)
    if not isinstance(cases, CaseSet):
        cases = load_cases(cases, dt=config.plant.dt_s, case_ids=[str(case_id)])
    elif abs(cases.dt - config.plant.dt_s) > 1e-12:
        cases = CaseSet.from_cases(cases.cases, dt=config.plant.dt_s, rejected=cases.rejected)
    return case_story(cases, str(case_id), config)

