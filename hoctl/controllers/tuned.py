"""HOSMC-NN-PSO and HOSMC-NN-IPSO: HOSMC-NNA with its initial network weights Ŵ(0) tuned offline
by PSO or IPSO (paper §6), then adapted online as usual."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from hoctl.controllers.hosmc_nna import HOSMCNNA
from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["HOSMCNNIPSO", "HOSMCNNPSO", "TunedHOSMCNNA", "shipped_params_file"]


def shipped_params_file(name: str) -> Path:
    """The params file shipped with hoctl for controller ``name`` (paper scenario, paper arm)."""
    return Path(str(resources.files("hoctl.data").joinpath("tuned", f"{name}.json")))


class TunedHOSMCNNA(HOSMCNNA):
    """HOSMC-NNA whose parameters come from a params file (``hoctl tune`` writes them).

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params_file: A file written by ``hoctl tune`` (or
            :meth:`hoctl.tuning.TuningResult.save_params`);
            default: the file shipped with hoctl (tuned on the paper scenario for the paper's arm;
            ``hoctl tune --optimizer ...`` regenerates it).
        **params: Any :class:`HOSMCNNA` parameter; overrides the file (e.g. ``W0=``).
    """

    name = "hosmc-nn-tuned"

    def __init__(self, model, *, params_file=None, **params) -> None:
        from hoctl.tuning.tune import load_params

        path = Path(params_file) if params_file is not None else shipped_params_file(self.name)
        if params_file is None and not path.is_file():
            raise HoctlError(
                f"the shipped parameters of {self.name!r} are missing ({path}); reinstall hoctl "
                "or pass params_file=."
            )
        data = load_params(path)
        tuned = {k: v for k, v in data["params"].items() if k != "uncertainty"}
        merged = {**tuned, **params}
        self.params_file = str(path)
        try:
            super().__init__(model, **merged)
        except HoctlError as exc:
            if "W0 must have shape" in str(exc):
                raise InvalidParameterError(
                    f"the parameters in {path} were tuned for another robot ({exc}); tune for this "
                    "robot with `hoctl tune --robot ...` and pass params_file= (CLI: --params)."
                ) from exc
            raise

    def params(self):
        p = super().params()
        p["params_file"] = self.params_file
        return p


class HOSMCNNPSO(TunedHOSMCNNA):
    """HOSMC-NNA with Ŵ(0) tuned by standard PSO (shipped: the paper scenario)."""

    name = "hosmc-nn-pso"


class HOSMCNNIPSO(TunedHOSMCNNA):
    """HOSMC-NNA with Ŵ(0) tuned by IPSO (shipped: the paper scenario)."""

    name = "hosmc-nn-ipso"
