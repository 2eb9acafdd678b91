"""The thesis's path and motion-law variants: one table each, the case keys that make a variant
and the name the report gives it.

``adeptsim reproduce`` builds its cases from these tables (:func:`path_overrides`,
:func:`law_overrides`) and the report recognises a case's variant from them
(:func:`path_label`, :func:`law_label`), so a variant is defined in one place.  Lengths in m.
"""

from __future__ import annotations

#: Path variant -> its blend (``path.blend`` keys): d = e = 25 mm (chapters 3-4), the extended
#: Lamé of section 4.4 (e = 175 mm), the rays of Table 3.1 (e = 44.5 mm) and the extended
#: clothoid (e = 44 mm).
PATHS = {
    "lame": {"type": "lame", "d": 0.025, "e": 0.025},
    "clothoid": {"type": "clothoid", "d": 0.025, "e": 0.025},
    "polar": {"type": "polar", "d": 0.025, "e": 0.025},
    "lame_ext": {"type": "lame", "d": 0.025, "e": 0.175},
    "lame_ext_3_1": {"type": "lame", "d": 0.025, "e": 0.0445},
    "clothoid_ext": {"type": "clothoid", "d": 0.025, "e": 0.044},
}
#: Law variant -> its ``profile`` keys (Table 3.4's laws).
LAWS = {
    "poly7": {"law": "poly7"},
    "bangbang": {"law": "bangbang"},
    "trapezoid_1_4": {"law": "trapezoid", "accel_fraction": 0.25},
    "trapezoid_1_8": {"law": "trapezoid", "accel_fraction": 0.125},
}
#: The report's names of the variants.
PATH_NAMES = {"lame": "Lamé", "clothoid": "clothoid", "polar": "polar", "lame_ext": "Lamé ext",
              "clothoid_ext": "clothoid ext"}
LAW_NAMES = {"poly7": "7th-degree polynomial", "bangbang": "bang-bang",
             "trapezoid_1_4": "1/4 trapezoid", "trapezoid_1_8": "1/8 trapezoid"}


def same(a: float, b: float, tol: float = 1e-9) -> bool:
    """``a`` and ``b`` equal within ``tol`` (a case's value against a variant's)."""
    return abs(float(a) - float(b)) <= tol


def path_overrides(name: str) -> list[str]:
    """The ``--set`` overrides of path variant ``name``."""
    return [f"path.blend.{k}={v}" for k, v in PATHS[name].items()]


def law_overrides(name: str) -> list[str]:
    """The ``--set`` overrides of law variant ``name``."""
    return [f"profile.{k}={v}" for k, v in LAWS[name].items()]


def path_label(blend: dict) -> str:
    """The variant of a blend (:data:`PATHS`; a Lamé blend of degree 3 only), else a label of
    its own: ``lame_m<degree>_d<mm>_e<mm>``, ``sharp`` or ``<type>_d<mm>_e<mm>``."""
    t, d, e = blend["type"], blend["d"], blend["e"]
    if t == "lame" and not same(blend.get("degree", 3.0), 3.0):
        return f"lame_m{blend['degree']:g}_d{d * 1e3:g}_e{e * 1e3:g}"
    for name, b in PATHS.items():
        if t == b["type"] and d is not None and e is not None and same(d, b["d"]) and same(e, b["e"]):
            return name
    if t == "sharp":
        return "sharp"
    return f"{t}_d{d * 1e3:g}_e{e * 1e3:g}"


def law_label(profile: dict) -> str:
    """The variant of a profile section (:data:`LAWS`), else ``trapezoid_<tau>`` or the law."""
    law = profile["law"]
    if law == "trapezoid":
        tau = profile["accel_fraction"]  # the schema writes the law's default into the case
        for name, p in LAWS.items():
            if p["law"] == "trapezoid" and same(tau, p["accel_fraction"]):
                return name
        return f"trapezoid_{tau:g}"
    return law
