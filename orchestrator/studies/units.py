"""The units of the studies' result files: one table, so that every CSV and JSON says its units the same way.

Files for tools (CSV, JSON) hold SI values (shares as fractions [1], MSI in % as ISO 2631-1 defines it, speeds
in knots as the sea states are given); every CSV column is named ``name [unit]`` and every JSON of rows carries
``units``, a map of its keys to their units. The Markdown tables and the plots show readable units (mm, % of the
time, degrees), each in its column or axis label.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["UNITS", "csv_record", "units_of"]

UNITS = {
    "rms_acc": "m/s2", "rms_travel": "m", "rms_pontoon": "m", "rms_U": "N",
    "rms_heave": "m", "rms_pitch": "rad", "rms_roll": "rad",
    "rms_acc_centre": "m/s2", "rms_acc_bow": "m/s2", "rms_acc_seat": "m/s2",
    "wrms": "m/s2", "crest": "1", "vdv": "m/s1.75", "wrms_f": "m/s2", "msdv": "m/s1.5", "msi": "%",
    "duration": "s", "exposure": "s",
    "air": "1", "air_events": "1", "on_stops": "1", "past_stroke": "1", "emergence": "1",
    "contact_ratio": "1", "force_ratio": "1", "peak_force_ratio": "1", "valid": "1",
    "heading_deg": "deg", "held_kn": "kn", "speed_held_kn": "kn",
    "quarter_rms_acc": "m/s2", "quarter_msi": "%", "quarter_held_kn": "kn",
}  # fmt: skip
"""Every numeric key of a study's rows: its unit (SI; ``1`` a ratio or a share as a fraction)."""


def csv_record(record: Mapping[str, Any]) -> dict[str, Any]:
    """A row for a CSV: each key with a unit named ``key [unit]`` (`UNITS`), text keys as they are."""
    return {f"{k} [{UNITS[k]}]" if k in UNITS else k: v for k, v in record.items()}


def units_of(keys) -> dict[str, str]:
    """The units of those of `keys` that have one (a JSON's ``units``)."""
    return {k: UNITS[k] for k in keys if k in UNITS}
