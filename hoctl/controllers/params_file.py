"""The tuned-parameters file: a JSON file of controller parameters and how they were found.

``hoctl tune`` (:meth:`hoctl.tuning.TuningResult.save_params`) writes it; the tuned controllers
(``hosmc-nn-pso``, ``hosmc-nn-ipso``) and ``hoctl simulate --params`` read it. Format
``hoctl.tuned-params/1``::

    {"format": "hoctl.tuned-params/1", "controller": "hosmc-nna", "optimizer": "ipso",
     "params": {"W0": [[...], ...], ...}, "best_fitness": ..., "baseline_fitness": ..., ...}
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

from hoctl.errors import HoctlError

__all__ = [
    "COMPATIBLE",
    "PARAMS_FORMAT",
    "check_params_for",
    "load_params",
    "save_params",
    "shipped_params_file",
]

#: Controllers that can use a file tuned for controller ``key``.
COMPATIBLE = {"hosmc-nna": ("hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")}

#: The format tag of a tuned-parameters file.
PARAMS_FORMAT = "hoctl.tuned-params/1"


def shipped_params_file(name: str) -> Path:
    """The params file shipped with hoctl for controller ``name`` (paper scenario, paper arm)."""
    return Path(str(resources.files("hoctl.data").joinpath("tuned", f"{name}.json")))


def load_params(path: str | os.PathLike) -> dict[str, Any]:
    """The content of a tuned-parameters file (``data["params"]`` are the controller's).

    Raises:
        HoctlError: Missing or malformed file.
    """
    from hoctl._io import read_json

    data = read_json(path, "params file")
    if (
        not isinstance(data, dict)
        or data.get("format") != PARAMS_FORMAT
        or not isinstance(data.get("params"), dict)
    ):
        raise HoctlError(f"'{path}' is not a hoctl tuned-parameters file.")
    return data


def save_params(
    path: str | os.PathLike, controller: str, params: dict[str, Any], **info: Any
) -> Path:
    """Write a tuned-parameters file atomically.

    Args:
        path: The file.
        controller: The registered name of the controller the parameters are for.
        params: Its keyword parameters (plain JSON data).
        **info: How they were found (optimiser, fitness, budget, problem, command ...).

    Raises:
        HoctlError: An unwritable folder.
        ValueError: Non-finite numbers in the parameters.
    """
    from hoctl._io import jsonable, write_text

    payload = {"format": PARAMS_FORMAT, "controller": controller, "params": params, **info}
    text = json.dumps(jsonable(payload), indent=1, allow_nan=False)
    return write_text(path, text)


def check_params_for(data: dict[str, Any], robot, controller: str, where: str = "the file") -> None:
    """Refuse a tuned-parameters file made for another robot or another controller.

    The file's robot record (``problem.robot``: name, URDF SHA-256, joints) must match ``robot``'s
    :meth:`~hoctl.Robot.provenance`; files without one (written before robots were recorded)
    are accepted.

    Raises:
        HoctlError: Another robot (other joints, or another URDF), or another controller.
    """
    made_for = data.get("controller")
    problem = data.get("problem")
    if not isinstance(made_for, (str, type(None))) or not isinstance(problem, (dict, type(None))):
        raise HoctlError(
            f"{where} is not a hoctl tuned-parameters file: its 'controller' must be a name and "
            "its 'problem' a table."
        )
    if made_for and controller not in COMPATIBLE.get(made_for, (made_for,)):
        raise HoctlError(
            f"{where} holds parameters tuned for controller {made_for!r}, not {controller!r}; "
            f"run it with --controller {made_for} or tune {controller!r}."
        )
    record = (data.get("problem") or {}).get("robot")
    if not isinstance(record, dict):
        return
    mine = robot.provenance()
    same = record.get("joints") == mine["joints"] and (
        record.get("sha256") == mine["sha256"] or not record.get("sha256") or not mine["sha256"]
    )
    if not same:
        raise HoctlError(
            f"{where} was tuned for robot {record.get('name')!r} (joints {record.get('joints')}), "
            f"not for {robot.name!r} (joints {mine['joints']}); tune for this robot with "
            "`hoctl tune --robot ...`."
        )
