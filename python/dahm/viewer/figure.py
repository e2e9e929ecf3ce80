"""The viewer's figure: a plotly `Figure` (a subclass, so it is one) whose
pages open on the frame shown and play at the animation's own pace, its
layout (equal axis scales, ranges fixed for every frame) and its animation
controls (a slider, play, pause and from-the-start buttons). Imports plotly:
imported only when a picture is drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import plotly.graph_objects as go

_F64 = npt.NDArray[np.float64]

#: The name of the play button (its arguments pace a page's animation).
PLAY = "play"
#: Sliders with more steps than this hide their tick labels (the current one is shown above).
MAX_TICK_LABELS = 24
#: A page's script (run once the figure is drawn) that keeps an animation interrupted by pause or the
#: slider quiet: plotly.js rejects the interrupted animation's promise with no reason and nothing catches
#: it, which the console reports as an error. Other rejections are reported as before.
QUIET_INTERRUPTS = (
    "if (!window.dahmQuietInterrupts) { window.dahmQuietInterrupts = true;"
    " window.addEventListener('unhandledrejection',"
    " function (e) { if (e.reason === undefined) e.preventDefault(); }); }"
)


class Figure(go.Figure):  # type: ignore[misc]
    """A `plotly.graph_objects.Figure` as `dahm.view` makes it.

    It is plotly's figure in every way but the defaults of `write_html` and
    `to_html` for an animation: ``auto_play=False`` (a page opens on the
    frame shown — a solution's answer, a plan's start — and plays when
    asked), ``animation_opts`` the pace of the figure's play button (no
    tweening between frames), and a ``post_script`` (`QUIET_INTERRUPTS`,
    before any of yours) that keeps the console quiet when pause or the
    slider interrupts a playing animation. Pass ``auto_play`` or
    ``animation_opts`` to override them.
    """

    def _page(self, args: tuple[Any, ...], kwargs: dict[str, Any], before: int) -> dict[str, Any]:
        """`kwargs` with the viewer's defaults, unless `args` already reach
        ``auto_play`` (the `before`-th positional argument)."""
        if len(args) < before:
            kwargs.setdefault("auto_play", False)
            opts = play_options(self)
            if opts is not None:
                kwargs.setdefault("animation_opts", opts)
                theirs = kwargs.get("post_script")
                scripts = [] if theirs is None else [theirs] if isinstance(theirs, str) else list(theirs)
                kwargs["post_script"] = [QUIET_INTERRUPTS, *scripts]
        return kwargs

    def to_html(self, *args: Any, **kwargs: Any) -> str:
        """plotly's `to_html`, opening on the frame shown.

        Args:
            *args: As for plotly.
            **kwargs: As for plotly (``include_plotlyjs="cdn"`` for a page
                that loads plotly.js from its CDN).

        Returns:
            The HTML.
        """
        return str(super().to_html(*args, **self._page(args, kwargs, 2)))

    def write_html(self, *args: Any, **kwargs: Any) -> Any:
        """plotly's `write_html`, opening on the frame shown: one
        self-contained page (plotly.js embedded, about 4.8 MB; opens with no
        network) unless ``include_plotlyjs="cdn"`` (a small page that loads
        plotly.js from its CDN).

        Args:
            *args: As for plotly (first the file).
            **kwargs: As for plotly.

        Returns:
            What plotly returns (None).
        """
        return super().write_html(*args, **self._page(args, kwargs, 3))


def play_options(fig: Any) -> dict[str, Any] | None:
    """The animation options of a figure's play button, or None."""
    for menu in fig.layout.updatemenus or ():
        for button in menu.buttons or ():
            if button.name == PLAY:
                return dict(button.args[1])
    return None


@dataclass(frozen=True)
class Bounds:
    """The box the axes show: every frame's geometry, with a margin."""

    lo: _F64
    hi: _F64

    @classmethod
    def of(cls, points: Sequence[_F64], dim: int, margin: float = 0.05) -> Bounds:
        """The bounds of point sets (NaN ignored), grown by `margin` of the largest side.

        Args:
            points: Arrays (K, dim).
            dim: 2 or 3.
            margin: The share of the largest side added on every side.

        Returns:
            The bounds (a unit box around the origin when there is nothing).
        """
        pts = [p.reshape(-1, dim) for p in points if p.size]
        if not pts:
            return cls(-np.ones(dim), np.ones(dim))
        allp = np.concatenate(pts)
        lo, hi = np.nanmin(allp, axis=0), np.nanmax(allp, axis=0)
        pad = margin * max(float((hi - lo).max()), 1e-9)
        return cls(lo - pad, hi + pad)


def base_layout(dim: int, bounds: Bounds, title: str) -> dict[str, Any]:
    """The layout: a white template, equal scales on fixed ranges, the
    legend on the right, the camera kept across frames.

    Args:
        dim: 2 or 3.
        bounds: What the axes show.
        title: The title.

    Returns:
        The layout as a dict.
    """
    lo, hi = bounds.lo.tolist(), bounds.hi.tolist()
    layout: dict[str, Any] = dict(
        template="plotly_white",
        title=dict(text=title, x=0.02, xanchor="left"),
        hovermode="closest",
        uirevision="dahm",
        legend=dict(itemsizing="constant", tracegroupgap=8),
        margin=dict(l=40, r=20, t=70, b=40),
    )
    if dim == 2:
        layout["xaxis"] = dict(title="x", range=[lo[0], hi[0]], constrain="domain", zeroline=False)
        layout["yaxis"] = dict(
            title="y", range=[lo[1], hi[1]], scaleanchor="x", scaleratio=1, constrain="domain", zeroline=False
        )
    else:
        span = np.array(hi) - np.array(lo)
        ratio = span / span.max()
        layout["scene"] = dict(
            xaxis=dict(title="x", range=[lo[0], hi[0]]),
            yaxis=dict(title="y", range=[lo[1], hi[1]]),
            zaxis=dict(title="z", range=[lo[2], hi[2]]),
            aspectmode="manual",  # equal scales: the ratio of the box is the ratio of its ranges
            aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
        )
    return layout


@dataclass(frozen=True)
class Step:
    """One frame of an animation.

    Attributes:
        data: The animated traces' new values (in the order of `traces` of `animate`).
        title: The title shown with it.
        label: Its slider label.
    """

    data: list[Any]
    title: str
    label: str


def animate(
    steps: Sequence[Step], traces: Sequence[int], frame_ms: int, active: int
) -> tuple[list[Any], dict[str, Any]]:
    """The frames of an animation and the layout of its controls: a slider
    and play / pause / from-the-start buttons.

    Every frame replaces only the animated traces (the obstacles are drawn
    once) and the title; frames change without tweening.

    Args:
        steps: The frames.
        traces: The indices of the traces the frames replace.
        frame_ms: How long play shows each frame.
        active: The frame the figure shows.

    Returns:
        (frames, layout): the frames as dicts, and the layout's
        ``updatemenus``, ``sliders`` and bottom margin.
    """
    names = [str(k) for k in range(len(steps))]
    frames = [
        dict(name=name, data=s.data, traces=list(traces), layout=dict(title=dict(text=s.title)))
        for name, s in zip(names, steps)
    ]
    still = dict(mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))
    play = dict(
        mode="immediate", fromcurrent=True, frame=dict(duration=frame_ms, redraw=True), transition=dict(duration=0)
    )
    restart = dict(mode="immediate", frame=dict(duration=frame_ms, redraw=True), transition=dict(duration=0))
    many = len(steps) > MAX_TICK_LABELS
    layout = dict(
        updatemenus=[
            dict(
                type="buttons",
                direction="left",
                x=0.0,
                y=0.0,
                xanchor="left",
                yanchor="top",
                pad=dict(t=40, r=10),
                showactive=False,
                buttons=[
                    dict(label="▶ play", name=PLAY, method="animate", args=[None, play]),
                    dict(label="pause", name="pause", method="animate", args=[[None], still]),
                    dict(label="from the start", name="from the start", method="animate", args=[names, restart]),
                ],
            )
        ],
        sliders=[
            dict(
                active=active,
                x=0.3,
                len=0.7,
                y=0.0,
                yanchor="top",
                pad=dict(t=30),
                currentvalue=dict(prefix="", visible=True, xanchor="left", font=dict(size=13, color="#2a3f5f")),
                font=dict(color="rgba(0,0,0,0)") if many else {},
                ticklen=0 if many else 7,
                minorticklen=0 if many else 4,
                steps=[dict(label=s.label, method="animate", args=[[name], still]) for name, s in zip(names, steps)],
            )
        ],
        margin=dict(l=40, r=20, t=70, b=110),
    )
    return frames, layout
