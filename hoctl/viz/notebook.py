"""Results in Jupyter: a result's summary as an HTML table (``SimResult._repr_html_``) and the
playback as an inline frame (:func:`show`). Plain HTML strings, no IPython needed: a notebook
displays any object with ``_repr_html_``.
"""

from __future__ import annotations

import html
from typing import Any

from hoctl.sim.summary import result_html

__all__ = ["Playback", "result_html", "show"]


class Playback:
    """The playback page of some results, shown inline in a notebook (an ``<iframe>`` holding
    the self-contained page of :func:`~hoctl.viz.meshcat.render_html`).

    Attributes:
        page: The HTML page. height: The frame's height [px].
    """

    def __init__(self, page: str, height: int = 520) -> None:
        self.page, self.height = page, int(height)

    def _repr_html_(self) -> str:
        return (
            f'<iframe srcdoc="{html.escape(self.page, quote=True)}" '
            f'style="width: 100%; height: {self.height}px; border: 0" '
            'sandbox="allow-scripts" title="hoctl playback"></iframe>'
        )


def show(results: Any, *, height: int = 520, **options: Any) -> Playback:
    """The playback of ``results`` for a notebook cell: the page of
    :func:`~hoctl.viz.meshcat.render_html` (``options`` as there) in an inline frame.

    Returns:
        A :class:`Playback`, displayed by Jupyter when it ends a cell.
    """
    from hoctl.viz.meshcat import render_html

    return Playback(render_html(results, **options), height=height)
