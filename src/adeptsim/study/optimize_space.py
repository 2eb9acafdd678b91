"""The search space of ``adeptsim optimize``: dotted case keys checked against the case schema,
and a trial's sample of them with the conditional rules of the Adept cycle.

The schema is read from the pydantic models of :mod:`adeptsim.spec` (never hard-coded), so
keys a newer schema adds (``profile.shaper.type``, a motion law's parameters) are searchable
as soon as they exist.  Conditional keys:

* a polar blend is symmetric: its ``e`` is not sampled but set to ``d``;
* a clothoid pair exists only for ``1/k* < e/d < k*`` (eq. 3.12): ``e`` is sampled inside
  that window (intersected with its range) once ``d`` is known;
* a sharp corner has no ``d``, ``e`` or ``degree``;
* ``profile.cycle_time`` is put on the sampling grid (a multiple of ``1/sampling.rate``, as
  the thesis's cycle times are), so that every sampled trajectory has a node at ``t_f``; it is
  not sampled for a law whose cycle time is an output (:func:`cycle_time_applies`:
  ``time_optimal``, ``elastic_optimal`` with ``objective: time``), which the schema accepts
  but does not use, so that it is no dimension of such a trial;
* the parameters of a motion law the base case sets (``profile.ocp_intervals`` of a base case
  of law ``elastic_optimal``) are dropped for a trial of another law, which does not take
  them (:func:`drop_foreign_law_keys`);
* ``none`` is a choice of a key in an optional section (``profile.shaper.type: [none, zv]``):
  it leaves the section out (no shaper);
* any other key is sampled only where it applies: where the case, with the choices of this
  trial, accepts a value of its range (``profile.accel_fraction`` only for the trapezoid law,
  a shaper's parameters only with a shaper).
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..profile import LAWS
from ..spec import Case, SamplingSpec
from ..spec.space import Dimension, optional_parent as _optional_parent


def optional_parent(key: str) -> str | None:
    """The optional section of the case that ``key`` lies in (:func:`adeptsim.spec.space.optional_parent`)."""
    return _optional_parent(key, Case)

# ---- sampling ---------------------------------------------------------------------------------


def get_key(data: dict, key: str, default=None):
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def set_key(data: dict, key: str, value) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def apply_params(data: dict, params: dict) -> dict:
    """Set a trial's ``params`` in case ``data`` (in place) as :func:`sample` did: ``none`` for a
    key of an optional section leaves the section out."""
    for key, value in params.items():
        parent = optional_parent(key) if value in (None, "none") else None
        if parent:
            set_key(data, parent, None)
        else:
            set_key(data, key, value)
    if "profile.law" in params:
        drop_foreign_law_keys(data)
    return data


#: Laws whose cycle time is an output, not ``profile.cycle_time``: law -> does it use
#: ``profile.cycle_time`` given the profile section (a dict).  The schema accepts a cycle time
#: with every law, so the applicability probe of :func:`sample` cannot tell.
_OWN_DURATION = {
    "time_optimal": lambda prof: False,
    "elastic_optimal": lambda prof: (prof.get("objective") or "time") != "time",
}


def cycle_time_applies(data: dict) -> bool:
    """Does the motion law of case ``data`` use ``profile.cycle_time``?  Not for
    ``time_optimal`` and ``elastic_optimal`` with ``objective: time`` (the shortest cycle is
    their output)."""
    prof = data.get("profile") or {}
    rule = _OWN_DURATION.get(prof.get("law", "poly7"))
    return True if rule is None else bool(rule(prof))


def drop_foreign_law_keys(data: dict) -> dict:
    """Remove (in place) the ``profile`` keys of motion laws other than the law of ``data``
    (the parameters every law declares, :data:`adeptsim.profile.LAWS`): a base case of law
    ``elastic_optimal`` with ``ocp_intervals`` stays a valid case when a trial sets
    ``profile.law: poly7``."""
    prof = data.get("profile")
    if not isinstance(prof, dict) or prof.get("law") not in LAWS:
        return data
    own = set(LAWS[prof["law"]].parameters)
    for key in {p for cls in LAWS.values() for p in cls.parameters} - own:
        if prof.get(key) is not None:
            del prof[key]
    return data


def _validates(data: dict) -> bool:
    try:
        Case.model_validate(data)
    except ValidationError:
        return False
    return True


def _suggest_range(trial, dim: Dimension, low: float | None = None, high: float | None = None):
    lo = dim.low if low is None else low
    hi = dim.high if high is None else high
    if dim.integer:
        return trial.suggest_int(dim.key, int(round(lo)), int(round(hi)), log=dim.log)
    return trial.suggest_float(dim.key, lo, hi, log=dim.log)


def on_sampling_grid(t_f: float, rate) -> float:
    """``t_f`` rounded to a multiple of the sampling period ``1/rate`` (the nearest, and at
    least one period), so that the sampled trajectory has a node exactly at ``t_f``."""
    rate = float(rate) if rate is not None else float(SamplingSpec().rate)
    return max(1, round(t_f * rate)) / rate


def sample(trial, dims: list[Dimension], base: dict) -> tuple[dict, dict]:
    """Draw one design: returns (case data, params) where params maps every key set by this
    trial (sampled or tied) to its value.  Choices are drawn first, in the order of the space,
    then the ranges that apply to them (module doc)."""
    import copy

    from ..path.clothoid import ray_ratio_limit

    data = copy.deepcopy(base)
    params: dict[str, Any] = {}
    for dim in dims:
        if dim.choices is not None:
            value = trial.suggest_categorical(dim.key, list(dim.choices))
            if dim.optional_section and value in (None, "none"):
                set_key(data, dim.optional_section, None)  # no shaper (etc.): the section is absent
            else:
                set_key(data, dim.key, value)
            params[dim.key] = value
    if "profile.law" in params:
        drop_foreign_law_keys(data)
    blend = get_key(data, "path.blend.type", "lame")
    ranges = [d for d in dims if d.choices is None]
    # the blend first (d before e: polar, clothoid), then the keys that may depend on it
    rank = {"path.blend.d": 0, "path.blend.e": 1}
    order = sorted(ranges, key=lambda d: rank.get(d.key, 2))
    if blend == "polar":  # symmetric: tie e to d from the start, so that the probes below see a valid blend
        set_key(data, "path.blend.e", get_key(data, "path.blend.d", 0.025))
    for dim in order:
        if dim.key in ("path.blend.d", "path.blend.e", "path.blend.degree") and blend == "sharp":
            continue
        if dim.key == "path.blend.degree" and blend != "lame":
            continue
        if dim.key == "path.blend.e" and blend == "polar" and "path.blend.d" in params:
            continue  # tied below
        if dim.key == "path.blend.e" and blend == "clothoid":
            k = ray_ratio_limit()
            d = float(get_key(data, "path.blend.d", 0.025))
            lo, hi = max(dim.low, d / k * (1 + 1e-6)), min(dim.high, d * k * (1 - 1e-6))  # open window
            if lo > hi:
                from optuna import TrialPruned

                raise TrialPruned(f"no clothoid pair: e in [{dim.low:g}, {dim.high:g}] m and d = {d:g} m "
                                  f"break the ray-length ratio limit k* = {k:.4f} (eq. 3.12)")
            # a separate name: the window moves with d
            value = trial.suggest_float("path.blend.e|clothoid", lo, hi, log=dim.log)
            set_key(data, dim.key, value)
            params[dim.key] = value
            continue
        if dim.key == "profile.cycle_time" and not cycle_time_applies(data):
            continue  # the law's own output (time_optimal, elastic_optimal with objective time)
        probe_ok = False
        for v in (dim.low, dim.high):
            trial_data = copy.deepcopy(data)
            set_key(trial_data, dim.key, int(round(v)) if dim.integer else v)
            if _validates(trial_data):
                probe_ok = True
                break
        if not probe_ok and _validates(data):
            continue  # does not apply to this trial's choices
        value = _suggest_range(trial, dim)
        if dim.key == "profile.cycle_time":
            value = on_sampling_grid(value, get_key(data, "sampling.rate", None))
        set_key(data, dim.key, value)
        params[dim.key] = value
        if blend == "polar" and dim.key in ("path.blend.d", "path.blend.e"):
            set_key(data, "path.blend.d", value)
            set_key(data, "path.blend.e", value)
    if blend == "polar":
        d = params.get("path.blend.d", params.get("path.blend.e"))
        if d is not None:
            set_key(data, "path.blend.d", d)
            set_key(data, "path.blend.e", d)
            params["path.blend.d"] = params["path.blend.e"] = d
    return data, params


def overrides_of(params: dict) -> list[str]:
    """``--set`` overrides that reproduce ``params`` (values as YAML, floats exact)."""
    import yaml

    out = []
    for k, v in params.items():
        parent = optional_parent(k) if v in (None, "none") else None
        if parent:
            out.append(f"{parent}=null")
            continue
        text = yaml.safe_dump(v, default_flow_style=True).strip()
        if text.endswith("\n..."):
            text = text[: -len("\n...")]
        out.append(f"{k}={text.removesuffix('...').strip()}")
    return out
