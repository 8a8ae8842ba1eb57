"""A line's measurements in the service (issue 22): the checks of their columns and fields,
and the compressed storage of the arrays (float64 little-endian columns, zlib)."""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session, undefer

from trackvib.calibration.parameters import COLUMNS
from trackvib.geometry.recording import MAX_SAMPLES, RecordingError, finite_column
from trackvib.service.core.models import MeasurementRow

# Plausible magnitudes (assumed): beyond them the unit is likely wrong (um, m, g).
MAX_DEFLECTION_MM = 100.0
MAX_ACCELERATION_M_PER_S2 = 10_000.0


class ColumnError(RecordingError):
    """A column refused: its name, the message, the sample (or None)."""


def check_columns(kind: str, columns: dict[str, Any]) -> dict[str, np.ndarray]:
    """The kind's columns as float arrays, checked: every column present and as long as the
    chainage, the chainage strictly increasing (2 to MAX_SAMPLES samples), the values
    finite and plausible. Raises ColumnError naming the column."""
    names = COLUMNS[kind]
    out: dict[str, np.ndarray] = {}
    for name in names:
        if name not in columns:
            raise ColumnError(name, f"column {name!r} missing")
        out[name] = finite_column(name, columns[name], ColumnError)
    x = out[names[0]]
    if x.size < 2:
        raise ColumnError(names[0], "needs at least two samples")
    if x.size > MAX_SAMPLES:
        raise ColumnError(names[0], f"{x.size} samples, more than {MAX_SAMPLES}")
    back = np.flatnonzero(np.diff(x) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise ColumnError(
            names[0],
            f"chainage must increase strictly: sample {i} ({x[i]:g} m) follows {x[i - 1]:g} m",
            i,
        )
    for name in names[1:]:
        if out[name].size != x.size:
            raise ColumnError(name, f"{out[name].size} samples, the chainage {x.size}")
    if kind == "loaded_deflection":
        w = out["deflection_mm"]
        bad = np.flatnonzero((w <= 0) | (w > MAX_DEFLECTION_MM))
        if bad.size:
            i = int(bad[0])
            raise ColumnError(
                "deflection_mm",
                f"sample {i} is {w[i]:g} mm: a deflection under load is above 0 (down +) and "
                f"at most {MAX_DEFLECTION_MM:g} mm (assumed; is the unit mm?)",
                i,
            )
    if kind == "axle_box_acceleration":
        a = out["acceleration_m_per_s2"]
        bad = np.flatnonzero(np.abs(a) > MAX_ACCELERATION_M_PER_S2)
        if bad.size:
            i = int(bad[0])
            raise ColumnError(
                "acceleration_m_per_s2",
                f"sample {i} is {a[i]:g} m/s^2, beyond {MAX_ACCELERATION_M_PER_S2:g} "
                "(assumed; is the unit m/s^2?)",
                i,
            )
    return out


def pack(columns: dict[str, np.ndarray], order: tuple[str, ...]) -> bytes:
    stacked = np.stack([np.asarray(columns[c], dtype="<f8") for c in order])
    return zlib.compress(stacked.tobytes(), 6)


def unpack(row: MeasurementRow) -> dict[str, np.ndarray]:
    flat = np.frombuffer(zlib.decompress(row.data), dtype="<f8")
    return dict(zip(row.columns, flat.reshape(len(row.columns), row.samples), strict=True))


def get_with_data(session: Session, measurement_id: int) -> MeasurementRow | None:
    return session.scalar(
        select(MeasurementRow)
        .where(MeasurementRow.id == measurement_id)
        .options(undefer(MeasurementRow.data))
    )


def list_measurements(session: Session, line_id: str) -> list[MeasurementRow]:
    return list(
        session.scalars(
            select(MeasurementRow)
            .where(MeasurementRow.line_id == line_id)
            .order_by(MeasurementRow.id.desc())
        )
    )


def measurement_state(row: MeasurementRow) -> dict[str, Any]:
    """What an audit event keeps of a measurement."""
    return {
        "id": row.id,
        "line_id": row.line_id,
        "line_version": row.line_version,
        "kind": row.kind,
        "name": row.name,
        "measured_on": row.measured_on.isoformat() if row.measured_on else None,
        "fields": row.fields,
        "from_m": row.from_m,
        "to_m": row.to_m,
        "samples": row.samples,
    }


def check_vehicle(vehicle: Any, wheel: int) -> list[dict[str, Any]]:
    """Problems of an axle-box measurement's vehicle (the solver's own checks) and wheel
    (an index of its wheels, 0 = leading), as {"field", "msg"}; empty when both are fine."""
    from trackvib.solver import ScenarioError
    from trackvib.solver.merge import merge_presets
    from trackvib.solver.resolve import validate
    from trackvib.solver.scenario import parse_scenario

    try:
        v = validate(
            merge_presets(parse_scenario({"vehicle": vehicle, "speed_kmh": 0, "duration_s": 1}))
        )
    except ScenarioError as err:
        return [
            {"field": "vehicle", "msg": ".".join(map(str, e["loc"])) + ": " + e["msg"]}
            for e in err.errors
        ]
    n = int(np.asarray(v.vehicle.wheel_offset_m).size)
    if wheel >= n:
        return [
            {"field": "wheel", "msg": f"the vehicle has {n} wheels (0 to {n - 1}), not {wheel}"}
        ]
    return []
