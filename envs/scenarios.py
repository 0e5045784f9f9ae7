"""MPE2's scenarios under the names of the installed release: mpe2 1.2 renamed them
(``simple_spread_v3`` -> ``simple_spread_v4``, ``simple_tag_v3`` -> ``simple_tag_v4``,
``simple_line_v1`` -> ``simple_line_v2``, ``simple_formation_v1`` -> ``simple_formation_v2``)."""

from __future__ import annotations

import importlib
from types import ModuleType

VERSIONS = {"simple_spread": (4, 3), "simple_tag": (4, 3), "simple_line": (2, 1), "simple_formation": (2, 1)}


def scenario(name: str) -> ModuleType:
    """MPE2's module for the scenario ``name`` (``"simple_spread"``), the newest version installed."""
    if name not in VERSIONS:
        raise ValueError(f"scenario {name!r} is not one sb3-hgat builds on; known: {', '.join(VERSIONS)}")
    for version in VERSIONS[name]:
        try:
            return importlib.import_module(f"mpe2.{name}_v{version}")
        except ModuleNotFoundError:
            continue
    raise ImportError(f"the installed mpe2 has none of {', '.join(f'{name}_v{v}' for v in VERSIONS[name])}")
