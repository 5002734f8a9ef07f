"""HOSMC-NN-PSO and HOSMC-NN-IPSO: HOSMC-NNA with its initial network weights Ŵ(0) tuned offline
by PSO or IPSO (paper §6), then adapted online as usual."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hoctl.controllers.hosmc_nna import HOSMCNNA, HOSMCNNAParams
from hoctl.controllers.knowledge import Knowledge
from hoctl.controllers.params_file import load_params, shipped_params_file
from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["HOSMCNNIPSO", "HOSMCNNPSO", "TunedHOSMCNNA", "TunedParams"]


@dataclass(frozen=True, eq=False)
class TunedParams(HOSMCNNAParams):
    """:class:`~hoctl.controllers.HOSMCNNAParams` and the file they came from.

    Attributes:
        params_file: The tuned-parameters file read (``None``: the one shipped with hoctl).
    """

    params_file: str | None = None


class TunedHOSMCNNA(HOSMCNNA):
    """HOSMC-NNA whose parameters come from a params file (``hoctl tune`` writes them).

    The file's parameters are read first; keyword arguments (or a :class:`TunedParams`) override
    them. The file must have been tuned for a robot with this robot's joints: its Ŵ(0) has one row
    per joint.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`TunedParams` (its ``params_file`` is read); default: from the keywords.
        uncertainty: Uncertainty mode.
        **overrides: ``params_file=`` (a file written by ``hoctl tune`` or
            :meth:`hoctl.tuning.TuningResult.save_params`; default: the file shipped with hoctl,
            tuned on the paper scenario for the paper's arm) and any :class:`HOSMCNNAParams`
            field, which overrides the file (e.g. ``W0=``).

    Raises:
        InvalidParameterError: The file's Ŵ(0) does not fit this robot.
        HoctlError: A missing or malformed params file.
    """

    name = "hosmc-nn-tuned"
    Params = TunedParams

    def __init__(self, model, params=None, *, uncertainty=None, **overrides) -> None:
        if params is not None:
            overrides = {**params.as_dict(), **overrides}
        given = overrides.get("params_file")
        if given is not None and not isinstance(given, (str, os.PathLike)):
            raise InvalidParameterError(
                f"params_file must be the path of a tuned-parameters file, got {given!r}."
            )
        path = Path(given) if given is not None else shipped_params_file(self.name)
        if given is None and not path.is_file():
            raise HoctlError(
                f"the shipped parameters of {self.name!r} are missing ({path}); reinstall hoctl "
                "or pass params_file=."
            )
        tuned = {k: v for k, v in load_params(path)["params"].items() if k != "uncertainty"}
        merged = {**tuned, **overrides, "params_file": str(path)}
        self._check_rows(model, merged.get("W0"), path)
        super().__init__(model, uncertainty=uncertainty, **merged)

    @staticmethod
    def _check_rows(model, W0, path: Path) -> None:
        """Ŵ(0) has one row per joint of the robot it was tuned for."""
        if W0 is None:
            return
        n = model.n if isinstance(model, Knowledge) else model.nv
        rows = np.shape(W0)[-2] if np.ndim(W0) >= 2 else None
        if rows != n:
            raise InvalidParameterError(
                f"the parameters in {path} were tuned for a robot with {rows} joints, this one "
                f"has {n}; tune for this robot with `hoctl tune --robot ...` and pass "
                "params_file= (CLI: --params)."
            )

    @property
    def params_file(self) -> str:
        """The params file read."""
        return self.params.params_file


class HOSMCNNPSO(TunedHOSMCNNA):
    """HOSMC-NNA with Ŵ(0) tuned by standard PSO (shipped: the paper scenario)."""

    name = "hosmc-nn-pso"


class HOSMCNNIPSO(TunedHOSMCNNA):
    """HOSMC-NNA with Ŵ(0) tuned by IPSO (shipped: the paper scenario)."""

    name = "hosmc-nn-ipso"
