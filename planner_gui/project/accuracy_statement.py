"""The accuracy statement of a bid (SPEC §21): RMSEz over the block, its ASPRS (2023) vertical class, the
legacy figures, the low-confidence ground and how the accuracy will be checked.

Without a DEM the block's σz samples come from `block_sigma_samples`: the one place to change when the
block's σz comes from elsewhere (SPEC §16's one model), read by `core.standards.rmse_z`.  Over a DEM the RMSEz is
the terrain figures' own (`TerrainFigures.rmse_z_m`, the same formula): over every visible cell of the block,
whether the DEM was held whole or evaluated by windows with a sampled map (SPEC §19).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.block import block_grid, parallel_block_sigma, right_angle_block_sigma
from ..core.cost import BidInputs
from ..core.elevation_error import total_variance
from ..core.evaluation import DEFAULT_RESOLUTION, Evaluation, error_budget
from ..core.standards import (ASPRS_CHECKPOINT_ACCURACY_FACTOR, ASPRS_CHECKPOINTS_MIN, asprs_vertical_class_cm,
                              legacy_vertical_figures, rmse_z)
from ..geo.layout import located_plan, polygon_weights
from ..geo.located import LocatedBlock
from ..terrain.evaluate import TerrainFigures, TerrainResult
from .bidding import block_result
from .scenario import Scenario

@dataclass(frozen=True)
class AccuracyStatement:
    """What a bid states of its accuracy (metres unless named otherwise; shares are fractions of the block)."""

    rmse_z_m: float
    """√(mean σz²) over the block's points with stereo."""
    asprs_class_cm: float
    """The ASPRS (2023) vertical accuracy class: NVA RMSEz ≤ this many cm."""
    nva_95_m: float
    le90_m: float
    nmas_contour_interval_m: float
    no_stereo_share: float
    shadow_share: float | None
    """None without a DEM (flat ground casts no shadow)."""
    layover_share: float | None
    over_terrain: bool

    @property
    def low_confidence_share(self) -> float:
        """The block's ground without a usable stereo measurement: no stereo, shadow or layover."""
        return self.no_stereo_share + (self.shadow_share or 0.0) + (self.layover_share or 0.0)


def rmse_where(over_terrain: bool) -> str:
    """Where the RMSEz is taken, as the proposal's and the workbook's labels say it (SPEC §21)."""
    return "over the DEM" if over_terrain else "over the block"


def rmse_label(over_terrain: bool, unit: str = "") -> str:
    """The RMSEz's row label: ``RMSEz over the DEM`` or ``RMSEz over the block``, with `` (unit)`` if given."""
    return f"RMSEz {rmse_where(over_terrain)}" + (f" ({unit})" if unit else "")


STATEMENT_RESOLUTION = 1024
"""The statement's resolution across a parallel block (`core.block.block_grid`: 2,048 cells)."""

VERIFICATION = (f"Verification assumed: at least {ASPRS_CHECKPOINTS_MIN} independent checkpoints, each at least "
                f"{ASPRS_CHECKPOINT_ACCURACY_FACTOR:g} times as accurate as the data, spread over the open ground "
                "with stereo (ASPRS 2023, Edition 2). The RMSEz stated is the data's; the checkpoints' own error "
                "adds to what their test reports.")


def block_sigma_samples(scenario: Scenario, evaluation: Evaluation, bid: BidInputs, block: LocatedBlock | None
                        ) -> tuple[np.ndarray, np.ndarray | None]:
    """σz (m) at points standing for the block without a DEM, NaN where there is no stereo, and their weights
    (None: equal).

    The block figures' own cells (`core.block.block_grid`: across the block for a parallel mode, whose σz is
    the same all along its lines; a grid for right angle), from the plan's lines, weighted by the polygon's
    area in each when located (SPEC §16): the RMSEz is over the same ground as the shares.  (Over a DEM the
    terrain figures give it: `accuracy_statement`.)
    """
    mode = evaluation.mode
    # Finer than the shares' cells across a parallel block (σz climbs steeply at the edge of stereo, where
    # the root mean square is most sensitive); a 2-D mode keeps the block figures' grid.
    resolution = DEFAULT_RESOLUTION if mode.is_2d else STATEMENT_RESOLUTION
    if block is None:
        extent, weights = bid.block, None
    else:  # the polygon's area in each cell of its extent (SPEC §16), as the block figures weigh it
        extent = located_plan(scenario, block, bid.run_in_m).figures_block
        weights = polygon_weights(block, mode.is_2d, resolution).ravel()
    across, along = block_grid(mode, extent, resolution)
    budget = error_budget(scenario)
    if along is None:
        variances, stereo, _ground = parallel_block_sigma(scenario, mode, budget, extent, across)
    else:
        variances, stereo = right_angle_block_sigma(scenario, mode, budget, extent, across, along)
    sigma = np.where(stereo, np.sqrt(np.broadcast_to(total_variance(variances), stereo.shape)), np.nan)
    return sigma.ravel(), weights


def accuracy_statement(scenario: Scenario, evaluation: Evaluation, bid: BidInputs,
                       block: LocatedBlock | None = None, terrain: TerrainResult | None = None
                       ) -> AccuracyStatement:
    """The statement of SPEC §21 for one scenario over the project's block (over its DEM with ``terrain``: its
    figures, over every cell of the block even where ``terrain``'s map is sampled)."""
    if terrain is not None:
        return terrain_statement(terrain.figures)
    rmse = rmse_z(*block_sigma_samples(scenario, evaluation, bid, block))
    stereo = block_result(scenario, evaluation, bid, block).stereo_share
    return _statement(rmse, max(0.0, 1.0 - stereo), None, None, False)


def terrain_statement(figures: TerrainFigures) -> AccuracyStatement:
    """The statement over a DEM from its figures (over every cell of the block)."""
    return _statement(figures.rmse_z_m, figures.share_no_stereo, figures.share_shadow, figures.share_layover, True)


def _statement(rmse: float, no_stereo: float, shadow: float | None, layover: float | None,
               over_terrain: bool) -> AccuracyStatement:
    legacy = legacy_vertical_figures(rmse)
    return AccuracyStatement(rmse, asprs_vertical_class_cm(rmse), legacy["nva_95"], legacy["le90"],
                             legacy["nmas_contour_interval"], no_stereo, shadow, layover, over_terrain)


def class_words(statement: AccuracyStatement) -> str:
    """``the 5,600-cm class (NVA RMSEz ≤ 5,600 cm)``, as a bid names the class."""
    x = statement.asprs_class_cm
    if not math.isfinite(x):
        return "no class (no ground with stereo)"
    shown = f"{x:,.1f}".rstrip("0").rstrip(".")
    return f"the {shown}-cm class (NVA RMSEz ≤ {shown} cm)"
