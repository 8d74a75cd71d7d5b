"""Error budgets from the paper (Graham 1975, "Error estimates").

Realistic: values conveniently achieved (σR 15 m, SHORAN and altimeter 30 m);
optimistic: achievable with greater care and calibration (3 m, 10 m); average:
halfway between, as the paper's Figure 6 overall curve.  σψ is 0.1°, the only
orthogonality value the paper uses.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BudgetPreset:
    name: str
    sigma_range_m: float
    sigma_across_m: float
    sigma_vertical_m: float
    sigma_ortho_deg: float

    def as_fields(self) -> dict[str, float]:
        """The preset as scenario field values."""
        return {
            "sigma_range_m": self.sigma_range_m,
            "sigma_across_m": self.sigma_across_m,
            "sigma_vertical_m": self.sigma_vertical_m,
            "sigma_ortho_deg": self.sigma_ortho_deg,
        }


REALISTIC = BudgetPreset("realistic", 15.0, 30.0, 30.0, 0.1)
OPTIMISTIC = BudgetPreset("optimistic", 3.0, 10.0, 10.0, 0.1)
AVERAGE = BudgetPreset("average", 9.0, 20.0, 20.0, 0.1)
PRESETS: dict[str, BudgetPreset] = {p.name: p for p in (REALISTIC, OPTIMISTIC, AVERAGE)}
