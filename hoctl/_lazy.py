"""Names of a package imported on first use (PEP 562): :func:`lazy_names` gives the package its
``__getattr__`` and ``__dir__``, so that importing it imports none of its heavier modules."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["lazy_names"]


def lazy_names(
    package: str, names: dict[str, str], public: Iterable[str], submodules: Iterable[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``: each of ``names`` (name → module) is imported
    from its module when first asked for and kept in the package; each of ``submodules`` is
    ``package.<name>``; ``__dir__`` lists ``public`` and the submodules."""
    spaces = importlib.import_module(package).__dict__
    subs = tuple(submodules)
    listed = sorted(set(public) | set(subs))

    def __getattr__(name: str) -> Any:
        if name in subs:
            value = importlib.import_module(f"{package}.{name}")
        elif name in names:
            value = getattr(importlib.import_module(names[name]), name)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        spaces[name] = value
        return value

    def __dir__() -> list[str]:
        return listed

    return __getattr__, __dir__
