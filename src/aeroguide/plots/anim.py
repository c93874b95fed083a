"""Animations of runs: a top view and a side view per run, time-compressed, with a clock.

Each run is one column; the top row is the top view (x–y) and the bottom row the side view
(x–z: the cable's inclination); a single run has the two views next to each other. The views
follow the human (the camera steps when the human leaves the middle of the view). Drawn: the
human (circle) and the drone (square), the cable coloured by its tension (grey and dashed when
slack), the planar guidance force γ_xy, the felt planar force f_c,xy and the human velocity v_H
as arrows (fixed scales, given in the legend), the human's trail, the goals, a 1 m scale bar and
the clock with the time compression. Several runs (e.g. Γ and Γ_H for one subject and speed)
play in step.

:func:`animation_frames` yields RGB frames; :func:`write_animation` writes them as a GIF with
Pillow and as an MP4 with ``imageio-ffmpeg`` (an optional package: :func:`mp4_available`).

Examples
--------
>>> from aeroguide import Scenario, simulate
>>> track = Track.from_result(simulate(Scenario().with_updates({"sim.duration": 2.0})))
>>> frame = next(animation_frames([track], n_frames=2))
>>> frame.shape[1] >= 800, frame.dtype
(True, dtype('uint8'))
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import IO, Any

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from aeroguide.plots.style import OKABE_ITO

__all__ = [
    "FPS",
    "Track",
    "animation_frames",
    "animation_writers",
    "default_frames",
    "mp4_available",
    "write_animation",
]

FPS = 10
"""Frames per second of the written animations (GIF frame times are whole centiseconds)."""


FORCE_SCALE = 0.5
"""Arrow length per newton [m/N]."""
SPEED_SCALE = 5.0
"""Arrow length per metre per second [m per m/s]."""
VIEW_HALF_WIDTH = 3.0
"""Half width of the views around the human [m]."""
TRAIL = 20.0
"""Length of the human's trail [s]."""
VELOCITY_OFFSET = 0.3
"""The velocity arrow starts this far below the human in the top view [m] (apart from the
forces, which point the same way when walking straight)."""
_COLORS = {
    "human": OKABE_ITO["blue"],
    "drone": OKABE_ITO["orange"],
    "gamma": OKABE_ITO["vermillion"],
    "felt": OKABE_ITO["green"],
    "velocity": OKABE_ITO["purple"],
}


@dataclass(frozen=True, eq=False)
class Track:
    """What an animation needs of one run (arrays of shape (n,) or (n, 3), SI units).

    Attributes
    ----------
    label : str
        Column title.
    t : sample times [s]
    p_h, p_r : human (handle) and drone positions [m]
    v_h : human velocity [m/s]
    f_c, gamma : cable force on the human and guidance force γ [N]
    tension : cable tension [N] (zero when slack)
    goals : array of shape (k, 3), the goals in order [m]
    """

    label: str
    t: np.ndarray
    p_h: np.ndarray
    p_r: np.ndarray
    v_h: np.ndarray
    f_c: np.ndarray
    gamma: np.ndarray
    tension: np.ndarray
    goals: np.ndarray

    @classmethod
    def from_result(cls, result: Any, label: str | None = None) -> Track:
        """From a :class:`~aeroguide.sim.result.SimResult` or a realistic result (``p_v``)."""
        from aeroguide.plots import LAW_LABELS

        s = result.scenario
        p_r = result.p_v if hasattr(result, "p_v") else result.p_r
        law = LAW_LABELS.get(s.controller.law, s.controller.law)
        return cls(
            label=label or f"{s.name}: law {law}, $b_A$ = {s.robot.B_A[0, 0]:g} kg/s",
            t=np.asarray(result.t),
            p_h=np.asarray(result.p_h),
            p_r=np.asarray(p_r),
            v_h=np.asarray(result.v_h),
            f_c=np.asarray(result.f_c),
            gamma=np.asarray(result.gamma),
            tension=np.asarray(result.tension),
            goals=np.asarray(s.reference.goals, dtype=float),
        )


class _Column:
    """The artists of one run's two panels. The camera steps (it re-centres on the human when
    the human leaves the middle of the view), so between steps only the moving artists are
    redrawn on a cached background (blitting)."""

    def __init__(self, ax_top, ax_side, track: Track, t_max: float, norm: Normalize):
        self.track, self.ax_top, self.ax_side = track, ax_top, ax_side
        self.norm, self.cmap, self.t_max = norm, colormaps["viridis"], t_max
        self.center: np.ndarray | None = None
        ax_top.set_title(track.label, fontsize="medium")
        ax_top.set(xlabel="x [m]", ylabel="y [m]")
        ax_side.set(xlabel="x [m]", ylabel="height z [m]")
        for ax in (ax_top, ax_side):
            ax.set_aspect("equal")
            ax.grid(True, alpha=0.3)
        g = track.goals
        ax_top.plot(g[:, 0], g[:, 1], "x", color="k", ms=9, mew=2)
        ax_side.axhline(0.0, color="0.4", lw=1.5)  # the ground
        height = max(2.5, float(np.max(track.p_r[:, 2])) + 0.5)
        ax_side.set_ylim(-0.3, height)
        self.scale_bars = [ax.plot([], [], "k-", lw=3)[0] for ax in (ax_top, ax_side)]
        self.scale_texts = [ax.text(0, 0, "1 m", ha="center", va="bottom", fontsize="small")
                            for ax in (ax_top, ax_side)]  # fmt: skip

        def moving(artist):
            artist.set_animated(True)
            return artist

        self.trail = moving(ax_top.plot([], [], color=_COLORS["human"], lw=1.5, alpha=0.7)[0])
        self.cables = [moving(ax.plot([], [], lw=2.5)[0]) for ax in (ax_top, ax_side)]
        self.humans = [moving(ax.plot([], [], "o", color=_COLORS["human"], ms=9)[0])
                       for ax in (ax_top, ax_side)]  # fmt: skip
        self.drones = [moving(ax.plot([], [], "s", color=_COLORS["drone"], ms=9)[0])
                       for ax in (ax_top, ax_side)]  # fmt: skip
        self.arrows = [moving(self._arrow(ax_top, c, lw, alpha)) for c, lw, alpha in
                       ((_COLORS["gamma"], 6, 0.45), (_COLORS["felt"], 2, 1.0),
                        (_COLORS["velocity"], 2, 1.0))]  # fmt: skip
        self.clock = moving(ax_top.text(0.02, 0.95, "", transform=ax_top.transAxes, va="top",
                                        family="monospace", fontsize="small"))  # fmt: skip
        self.cable_text = moving(ax_side.text(0.02, 0.95, "", transform=ax_side.transAxes,
                                              va="top", fontsize="small"))  # fmt: skip

    def recenter(self, k: int) -> bool:
        """Move the camera if the human left the middle half of the view; whether it moved."""
        ph = self.track.p_h[k]
        w = VIEW_HALF_WIDTH
        if self.center is not None and np.all(np.abs(ph[:2] - self.center) < [w / 2, w / 4]):
            return False
        self.center = ph[:2].copy()
        cx, cy = self.center
        self.ax_top.set_xlim(cx - w, cx + w)
        self.ax_top.set_ylim(cy - 0.45 * w, cy + 0.45 * w)
        self.ax_side.set_xlim(cx - w, cx + w)
        for ax, bar, text in zip((self.ax_top, self.ax_side), self.scale_bars,
                                 self.scale_texts, strict=True):  # fmt: skip
            x0, _ = ax.get_xlim()
            y0, y1 = ax.get_ylim()
            y = y0 + 0.08 * (y1 - y0)
            bar.set_data([x0 + 0.3, x0 + 1.3], [y, y])
            text.set_position((x0 + 0.8, y + 0.02 * (y1 - y0)))
        return True

    def draw(self, k: int, compression: float) -> None:
        """Update the moving artists to sample ``k`` and draw them on the canvas."""
        tr = self.track
        ph, pr = tr.p_h[k], tr.p_r[k]
        t0 = np.searchsorted(tr.t, tr.t[k] - TRAIL)
        self.trail.set_data(tr.p_h[t0 : k + 1, 0], tr.p_h[t0 : k + 1, 1])
        slack = tr.tension[k] <= 0.0
        color = "0.55" if slack else self.cmap(self.norm(tr.tension[k]))
        for line, j in zip(self.cables, (1, 2), strict=True):
            line.set_data([ph[0], pr[0]], [ph[j], pr[j]])
            line.set_color(color)
            line.set_linestyle("--" if slack else "-")
        for h, d, j in zip(self.humans, self.drones, (1, 2), strict=True):
            h.set_data([ph[0]], [ph[j]])
            d.set_data([pr[0]], [pr[j]])
        below = ph - np.array([0.0, VELOCITY_OFFSET, 0.0])
        # γ wide underneath, f_c on top: the gap between the tips is the force error
        for arrow, origin, vec, scale in zip(
            self.arrows, (ph, ph, below), (tr.gamma[k], tr.f_c[k], tr.v_h[k]),
            (FORCE_SCALE, FORCE_SCALE, SPEED_SCALE), strict=True,
        ):  # fmt: skip
            arrow.xy = (origin[0] + scale * vec[0], origin[1] + scale * vec[1])
            arrow.set_position((origin[0], origin[1]))
        self.clock.set_text(
            f"t = {tr.t[k]:5.1f} s of {self.t_max:.0f} s   (played {compression:.0f}x faster)"
        )
        inclination = np.degrees(np.arctan2(np.hypot(*(pr - ph)[:2]), (pr - ph)[2]))
        state = "slack" if slack else f"tension {tr.tension[k]:.1f} N"
        self.cable_text.set_text(f"cable {inclination:.0f}° from vertical, {state}")
        for artist in (self.trail, *self.cables, *self.humans, *self.drones, *self.arrows,
                       self.clock, self.cable_text):  # fmt: skip
            artist.axes.draw_artist(artist)

    @staticmethod
    def _arrow(ax, color, lw, alpha):
        """A planar arrow in the top view (tip ``xy`` and tail ``xyann`` set per frame)."""
        style = {"arrowstyle": "-|>", "color": color, "lw": lw, "alpha": alpha,
                 "shrinkA": 0, "shrinkB": 0, "mutation_scale": 8 + 2 * lw}  # fmt: skip
        return ax.annotate("", xy=(0.0, 0.0), xytext=(0.0, 0.0), arrowprops=style)


def _mappable(norm, cmap):
    from matplotlib.cm import ScalarMappable

    return ScalarMappable(norm=norm, cmap=cmap)


def _legend(fig: Figure, axes, norm: Normalize) -> None:
    from matplotlib.lines import Line2D

    def arrow(name, what):
        return Line2D([], [], color=_COLORS[name], lw=2, marker=">", ms=6, label=what)

    handles = [
        Line2D([], [], color=_COLORS["human"], marker="o", ls="none", label="human"),
        Line2D([], [], color=_COLORS["drone"], marker="s", ls="none", label="drone"),
        Line2D([], [], color="0.55", ls="--", lw=2, label="slack cable"),
        arrow("gamma", rf"guidance force $\gamma_{{xy}}$ ({FORCE_SCALE:g} m/N)"),
        arrow("felt", rf"felt force $f_c$ ({FORCE_SCALE:g} m/N)"),
        arrow("velocity", rf"human velocity $v_H$, drawn {VELOCITY_OFFSET:g} m below "
              rf"({SPEED_SCALE:g} m per m/s)"),
        Line2D([], [], color="k", marker="x", ls="none", label="goals"),
    ]  # fmt: skip
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize="small")
    fig.colorbar(_mappable(norm, colormaps["viridis"]), ax=list(axes.ravel()), shrink=0.8,
                 label="cable tension [N]")  # fmt: skip


def default_frames(duration: float) -> int:
    """Frames for a run of ``duration`` [s]: two per second of run time, 24 to 120 (so a run
    of a minute or more plays in 12 s at :data:`FPS`, time-compressed)."""
    return int(np.clip(round(2.0 * duration), 24, 120))


def animation_frames(
    tracks: Sequence[Track], n_frames: int | None = None, width_px: int = 1024
) -> Iterator[np.ndarray]:
    """RGB frames (uint8, shape (height, width, 3)) of the runs side by side, the whole run
    in ``n_frames`` evenly spaced frames (default :func:`default_frames`).

    The frame size is a multiple of 16 pixels (what video encoders want); ``width_px`` ≥ 800.
    """
    if not tracks:
        raise ValueError("an animation needs at least one run")
    if n_frames is None:
        n_frames = default_frames(max(float(tr.t[-1]) for tr in tracks))
    if n_frames < 1 or width_px < 800:
        raise ValueError(f"n_frames = {n_frames} must be >= 1 and width_px = {width_px} >= 800")
    width_px = -(-width_px // 16) * 16
    one = len(tracks) == 1  # one run: top and side view next to each other
    height_px = 16 * round(width_px * (0.36 if one else 0.56) / 16)
    dpi = 100
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    if one:
        axes = fig.subplots(1, 2, squeeze=False)
        pairs = [(axes[0, 0], axes[0, 1])]
    else:
        axes = fig.subplots(2, len(tracks), squeeze=False, height_ratios=[1.0, 0.9])
        pairs = [(axes[0, c], axes[1, c]) for c in range(len(tracks))]
    t_max = max(float(tr.t[-1]) for tr in tracks)
    norm = Normalize(0.0, max(1e-9, 1.05 * max(float(np.max(tr.tension)) for tr in tracks)))
    cols = [_Column(*pair, tr, t_max, norm) for pair, tr in zip(pairs, tracks, strict=True)]
    _legend(fig, axes, norm)
    times = np.linspace(0.0, t_max, n_frames)
    compression = t_max / (n_frames / FPS) if n_frames > 1 else 1.0
    background = None
    for t in times:
        ks = [min(int(np.searchsorted(c.track.t, t)), c.track.t.size - 1) for c in cols]
        moved = [c.recenter(k) for c, k in zip(cols, ks, strict=True)]
        if background is None or any(moved):
            canvas.draw()  # everything but the moving artists
            fig.set_layout_engine("none")  # keep the first frame's layout
            background = canvas.copy_from_bbox(fig.bbox)
        canvas.restore_region(background)
        for c, k in zip(cols, ks, strict=True):
            c.draw(k, compression)
        yield np.asarray(canvas.buffer_rgba())[..., :3].copy()


def mp4_available() -> bool:
    """Whether ``imageio-ffmpeg`` (which brings its own ffmpeg) is installed."""
    return importlib.util.find_spec("imageio_ffmpeg") is not None


def write_animation(
    tracks: Sequence[Track],
    gif: IO[bytes] | str | os.PathLike,
    mp4: str | os.PathLike | None = None,
    n_frames: int | None = None,
    width_px: int = 1024,
) -> None:
    """Render :func:`animation_frames` once into a looping GIF (Pillow, 128-colour adaptive
    palette) and, if ``mp4`` is given, an H.264 MP4 (``imageio-ffmpeg``), both at :data:`FPS`.

    Raises
    ------
    ModuleNotFoundError
        ``mp4`` given without ``imageio-ffmpeg`` installed (checked before rendering).
    """
    from PIL import Image

    writer = None
    if mp4 is not None:
        import imageio_ffmpeg

    images = []
    try:
        for frame in animation_frames(tracks, n_frames, width_px):
            if mp4 is not None and writer is None:
                h, w = frame.shape[:2]
                writer = imageio_ffmpeg.write_frames(
                    str(mp4), (w, h), fps=FPS, codec="libx264", ffmpeg_log_level="error"
                )
                writer.send(None)
            if writer is not None:
                writer.send(frame.tobytes())
            images.append(Image.fromarray(frame).quantize(128, method=Image.Quantize.FASTOCTREE))
    finally:
        if writer is not None:
            writer.close()
    images[0].save(gif, format="GIF", save_all=True, append_images=images[1:],
                   duration=round(1000 / FPS), loop=0, optimize=True)  # fmt: skip


def animation_writers(tracks: Sequence[Track], mp4: bool | None = None) -> dict[str, Any]:
    """Writers ``f -> None`` of the GIF and (with ``imageio-ffmpeg``, or ``mp4=True``) the MP4
    of one animation, keyed ``"animation"`` and ``"animation_mp4"``, rendered once on first use
    (for :func:`aeroguide.io.output.write_files`)."""
    want_mp4 = mp4_available() if mp4 is None else mp4
    cache: dict[str, bytes] = {}

    def render() -> dict[str, bytes]:
        if not cache:
            import io
            import tempfile

            gif = io.BytesIO()
            with tempfile.TemporaryDirectory(prefix="aeroguide-mp4-") as d:
                path = os.path.join(d, "a.mp4")
                write_animation(tracks, gif, path if want_mp4 else None)
                if want_mp4:
                    with open(path, "rb") as f:
                        cache["animation_mp4"] = f.read()
            cache["animation"] = gif.getvalue()
        return cache

    keys = ["animation", "animation_mp4"] if want_mp4 else ["animation"]
    return {key: (lambda f, key=key: f.write(render()[key])) for key in keys}
