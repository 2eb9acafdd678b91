"""Human-readable rendering of a stage's ``--json`` metrics (the non-JSON output of the CLI).

The JSON keys carry their unit as a suffix (``max_torque_nm``, ``dt_s``, ``psd_peaks_hz``);
this module turns ``{"dt_s": 4.999999999999449e-05}`` into ``dt  50 us`` and
``{"settling_time_s": None}`` into ``settling_time  not within the window``: three
significant digits, an SI prefix for lengths and times, the unit spelled out.  Pure string
work (no numpy), so the CLI can import it at start-up.
"""

from __future__ import annotations

import math
from typing import Any

# JSON key suffix -> (unit shown, whether an SI prefix may scale it); longest suffixes first.
_SUFFIXES: tuple[tuple[str, str, bool], ...] = (
    ("_rad_s2", "rad/s^2", False),
    ("_rad_s", "rad/s", False),
    ("_m_s3", "m/s^3", False),
    ("_m_s2", "m/s^2", False),
    ("_m_s", "m/s", False),
    ("_nm", "N m", False),
    ("_hz", "Hz", False),
    ("_kg", "kg", False),
    ("_rad", "rad", False),
    ("_pa", "Pa", False),
    ("_n", "N", False),
    ("_j", "J", False),
    ("_m", "m", True),
    ("_s", "s", True),
)
_PREFIXES = ((1.0, ""), (1e-3, "m"), (1e-6, "u"), (1e-9, "n"))

# What a null (non-finite or undefined) metric means, where the key says it.
_NULL_MEANING = {"settling_time_s": "not within the window"}
# Units of keys that carry none in their name.
_UNIT_OF = {"points": "m"}
_ZERO_MEANING = {"settling_time_s": "inside the band from t_f on"}


def split_unit(key: str) -> tuple[str, str, bool]:
    """``"max_torque_nm"`` -> ``("max_torque", "N m", False)``; keys without a unit suffix
    come back whole with an empty unit."""
    for suffix, unit, scalable in _SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit, scalable
    return key, _UNIT_OF.get(key, ""), False


def _flat(value: Any) -> list[Any]:
    if isinstance(value, (list, tuple)):
        return [x for v in value for x in _flat(v)]
    return [value]


def number(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits, never in exponent notation for
    1e-3 <= |x| < 1e6; integers of more digits are shown whole (``1920``, not ``1.92e+03``)."""
    if isinstance(x, bool) or isinstance(x, int):
        return str(x)
    if x is None:
        return "n/a"
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    mag = math.floor(math.log10(abs(x)))
    if mag >= 6 or mag < -3:
        return f"{x:.{digits - 1}e}"
    decimals = max(digits - 1 - mag, 0)
    text = f"{x:.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _prefix(values: list[float]) -> tuple[float, str]:
    finite = [abs(v) for v in values if isinstance(v, (int, float)) and math.isfinite(v) and v != 0]
    if not finite:
        return 1.0, ""
    big = max(finite)
    for scale, p in _PREFIXES:
        if big >= scale:
            return scale, p
    return _PREFIXES[-1]


def _decimals(values: list[Any], digits: int = 3) -> int | None:
    """Decimals that give the largest finite float of ``values`` ``digits`` significant digits
    (None: no float, or one too large or small for fixed notation)."""
    floats = [abs(v) for v in values if isinstance(v, float) and math.isfinite(v) and v != 0]
    if not floats:
        return None
    mag = math.floor(math.log10(max(floats)))
    return None if mag >= 6 or mag < -3 else max(digits - 1 - mag, 0)


def _join(values: list[Any], scale: float, all_values: list[Any]) -> str:
    """Values of one group in a common fixed notation (the largest one sets the decimals)."""
    scaled = [v / scale if isinstance(v, (int, float)) and not isinstance(v, bool) and scale != 1 else v
              for v in values]
    if len(all_values) == 1:
        return "n/a" if scaled[0] is None else number(scaled[0])
    dec = _decimals([v / scale if isinstance(v, (int, float)) and scale != 1 else v for v in all_values])
    out = []
    for v in scaled:
        if v is None:
            out.append("n/a")
        elif dec is None or not isinstance(v, float) or not math.isfinite(v):
            out.append(number(v))
        else:
            text = f"{v:.{dec}f}"
            out.append(text[1:] if text.startswith("-") and float(text) == 0 else text)
    return ", ".join(out)


def format_value(key: str, value: Any) -> tuple[str, str]:
    """``(label, text)`` of one metric: the key without its unit suffix and the value with
    sensible digits and its unit."""
    label, unit, scalable = split_unit(key)
    if value is None:
        return label, _NULL_MEANING.get(key, "n/a (not finite or not defined)")
    if key in _ZERO_MEANING and value == 0:
        return label, _ZERO_MEANING[key]
    if isinstance(value, str):
        return label, value
    if isinstance(value, bool):
        return label, "yes" if value else "no"
    if isinstance(value, dict):
        inner = "; ".join(f"{k} {v}" for k, v in (format_value(k, v) for k, v in value.items()))
        return label, inner
    flat = _flat(value)
    if all(isinstance(v, str) for v in flat):
        return label, ", ".join(flat)
    if not all(v is None or isinstance(v, (int, float)) for v in flat):
        return label, str(value)
    scale, p = _prefix(flat) if scalable else (1.0, "")
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, (list, tuple)) for v in value):
        text = "; ".join(_join(list(row), scale, flat) for row in value)
    else:
        text = _join(flat, scale, flat)
    u = f"{p}{unit}"
    return label, f"{text} {u}".rstrip()


def _nested(d: dict[str, Any]) -> list[tuple[str, str]]:
    out = []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.extend((f"{k}.{label}", text) for label, text in _nested(v))
        else:
            out.append(format_value(k, v))
    return out


def format_metrics(metrics: dict[str, Any]) -> list[str]:
    """One aligned line per metric, indented by two spaces."""
    rows = []
    for k, v in metrics.items():
        cols = metrics.get(f"{split_unit(k)[0]}_columns")
        if k.endswith("_columns") and any(split_unit(o)[0] == k[: -len("_columns")] for o in metrics if o != k):
            continue  # shown with its table
        if isinstance(cols, list) and isinstance(v, list) and all(isinstance(r, list) for r in v):
            label, unit, _ = split_unit(k)
            for i, row in enumerate(v):
                cells = ", ".join(f"{c} {number(x)}" for c, x in zip(cols, row))
                rows.append((f"{label}[{i}]", f"{cells} {unit}".rstrip()))
            continue
        if isinstance(v, dict) and v:  # a nested table: one line per leaf, dotted labels
            rows.extend((f"{k}.{label}", text) for label, text in _nested(v))
            continue
        rows.append(format_value(k, v))
    if not rows:
        return []
    width = max(len(label) for label, _ in rows)
    return [f"  {label:<{width}}  {text}" for label, text in rows]
