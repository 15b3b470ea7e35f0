"""DP/W bounds from wheel torque and sinkage (Ch. 4, ``terralearn mech bounds``)."""

import json
from dataclasses import dataclass, field
from typing import Any, Optional

from . import _terralearn as _rs


@dataclass(frozen=True)
class DpwBounds:
    """Lower and upper bounds on DP/W, or ``feasible=False`` when no
    terrain in the model's parameter box matches the measurement.

    ``lower_optimum`` / ``upper_optimum`` (BAS, BRS): DP/W, Bekker
    parameters and contact angles at each optimum; ``parameters`` is the
    whole JSON object of ``terralearn mech bounds --json``.
    """

    model: str
    feasible: bool
    lower: Optional[float]
    upper: Optional[float]
    lower_optimum: Optional[dict] = None
    upper_optimum: Optional[dict] = None
    measurement: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict, repr=False)

    def __getitem__(self, key: str) -> Any:
        return self.parameters[key]


def dpw_bounds(model="bas", **measurement):
    """DP/W bounds (4.2.4) for one measurement, SI units.

    ``model="cras"`` or ``"bas"``: ``torque_nm``, ``load_n``, ``sinkage_m``,
    ``slip``; ``model="brs"``: ``slip1``, ``torque1_nm``, ``slip2``,
    ``torque2_nm``, ``load_n`` (or ``load1_n``/``load2_n``),
    ``relative_sinkage_m``. Optional: ``radius_m``, ``width_m`` (TORTOISE's
    wheel by default), ``starts``, ``seed`` (BAS/BRS random starts).
    """
    report = json.loads(_rs.dpw_bounds_json(model, **measurement))
    return DpwBounds(
        model=report["model"],
        feasible=report["feasible"],
        lower=report.get("lower"),
        upper=report.get("upper"),
        lower_optimum=report.get("lower_optimum"),
        upper_optimum=report.get("upper_optimum"),
        measurement=report.get("measurement", {}),
        parameters=report,
    )
