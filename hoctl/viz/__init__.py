"""Seeing results: the paper's figures (matplotlib) and Meshcat playback in the browser.

The submodules import matplotlib / meshcat only when used: ``hoctl.viz.plots`` and
``hoctl.viz.meshcat``.
"""

__all__: list[str] = []
