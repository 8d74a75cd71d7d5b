"""A project's images scenarios (``"mode": "images"``, SPEC §20) as the file holds them.

A project file's ``scenarios`` list may mix flown scenarios (the table's rows, `Scenario`) and images
scenarios.  `Project.images` keeps each images scenario as an `ImagesEntry`: its place in the file's
list, its JSON object as written (saved back as it came: the validator refuses unknown keys, so the
object is all the scenario is) and the validated `ImagesScenario` the σz model reads.  Loading splits
the list (`split_scenarios`); saving merges it back, every images scenario at its place
(`merge_scenarios`), so that a file round-trips unchanged.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

from ..core.image_scenario import ImagesScenario, images_scenario_from_dict, is_images_scenario
from ..core.plan_error import PlanError


@dataclass(frozen=True)
class ImagesEntry:
    """One images scenario of a project: where it stands in the file, its JSON object and its validated form."""

    place: int
    data: dict[str, Any] = field(compare=True)
    scenario: ImagesScenario = field(compare=False)

    @property
    def name(self) -> str:
        return self.scenario.name


def images_entry(place: int, data: Any, latitude_deg: float | None) -> ImagesEntry:
    """The validated entry of the file's ``scenarios[place]``; ``latitude_deg``: the located block's.

    Raises
    ------
    PlanError
        A value breaks its rule, named as ``scenarios[K].images[I].field``.
    """
    try:
        scenario = images_scenario_from_dict(data, latitude_deg)
    except PlanError as error:
        raise error.within(f"scenarios[{place}]") from None
    return ImagesEntry(place, copy.deepcopy(data), scenario)


def split_scenarios(items: list[Any], latitude_deg: float | None) -> tuple[list[Any], list[ImagesEntry]]:
    """The file's flown scenarios' objects (in order) and its images scenarios as entries.

    Each flown object comes with its own place, for error messages: a list of ``(place, object)``.
    """
    flown, images = [], []
    for place, item in enumerate(items):
        if is_images_scenario(item):
            images.append(images_entry(place, item, latitude_deg))
        else:
            flown.append((place, item))
    return flown, images


def merge_scenarios(flown: list[Any], images: list[ImagesEntry] | tuple[ImagesEntry, ...]) -> list[Any]:
    """The file's ``scenarios`` list: the flown scenarios' objects with every images scenario's at its place
    (in order of place; a place beyond the list's end appends)."""
    merged = list(flown)
    for entry in sorted(images, key=lambda e: e.place):
        merged.insert(min(entry.place, len(merged)), copy.deepcopy(entry.data))
    return merged


def relocated(images: list[ImagesEntry] | tuple[ImagesEntry, ...], latitude_deg: float | None) -> list[ImagesEntry]:
    """The entries validated again for a block at ``latitude_deg`` (a scenario without its own latitude takes
    the block's: moving the block moves its passes).

    Raises
    ------
    PlanError
        An entry cannot be evaluated at the new latitude.
    """
    return [images_entry(entry.place, entry.data, latitude_deg) for entry in images]


def block_latitude_deg(block: Any) -> float | None:
    """Latitude of a located block's centroid, degrees (an images scenario's passes and sphere); None: unlocated."""
    if block is None:
        return None
    from shapely.geometry import Polygon

    return float(Polygon(block.polygon).centroid.y)


def preset_scenario_data(name: str, sensor: str, beams: list[str], passes: list[str], look_sides: list[str],
                         required_sigma_z_m: float, latitude_deg: float | None = None) -> dict[str, Any]:
    """An images scenario's JSON object from the sensor presets (the app's pickers): one image per beam."""
    data: dict[str, Any] = {"name": name, "mode": "images", "earth": "sphere", "sensor": sensor, "beams": list(beams),
                            "passes": list(passes), "look_sides": list(look_sides),
                            "required_sigma_z_m": required_sigma_z_m}
    if latitude_deg is not None:
        data["latitude_deg"] = latitude_deg
    return data


PRESET_FIELDS = ("name", "mode", "earth", "sensor", "beams", "passes", "look_sides", "required_sigma_z_m",
                 "latitude_deg")
"""What `preset_scenario_data` sets: the app's pickers own these fields of an images scenario, and no other."""


def applied_to(data: dict[str, Any], picked: dict[str, Any]) -> dict[str, Any]:
    """The images scenario ``data`` with the pickers' fields (`PRESET_FIELDS`) as ``picked`` has them (one it
    leaves out, such as a blank latitude, taken away; images stated one by one replaced by the presets') and
    every other field kept: its imagery prices, its σ range, what the file says beyond the pickers."""
    replaced = set(PRESET_FIELDS) | {"images"}  # the presets' images replace images stated one by one
    if "images" in data:
        replaced.add("altitude_m")  # the orbit of those images, not the preset sensor's
    merged = {key: value for key, value in data.items() if key not in replaced or key in picked}
    merged.update(picked)
    return merged


def with_entry(images: list[ImagesEntry] | tuple[ImagesEntry, ...], index: int | None, data: dict[str, Any],
               place: int, latitude_deg: float | None) -> tuple[ImagesEntry, ...]:
    """The entries with entry ``index`` replaced by ``data`` (None: ``data`` added at ``place``), validated.

    Raises
    ------
    PlanError
        ``data`` breaks a rule (named as ``scenarios[K].field``).
    """
    entries = list(images)
    if index is None:
        entries.append(images_entry(place, data, latitude_deg))
    else:
        entries[index] = images_entry(entries[index].place, data, latitude_deg)
    return tuple(entries)
