"""The words of the run configuration (config.py): its error messages and its reference
table (``docs/config.md``), both read from the pydantic models' Field metadata (type,
default, range, description), so that a message and the docs never disagree with the
check itself.
"""

from __future__ import annotations

from typing import Any, Literal, get_args, get_origin

import annotated_types
import yaml
from pydantic import BaseModel
from pydantic.fields import FieldInfo

__all__ = ["CHECK_ERROR", "format_error", "reference_markdown"]

#: Error type of the checks that involve more than one key (config.py raises them).
CHECK_ERROR = "spinodal_check"


def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The model class in an annotation such as ``QuenchConfig | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in get_args(annotation):
        model = _model_of(arg)
        if model is not None:
            return model
    return None


def _field_at(
    root: type[BaseModel], loc: tuple[Any, ...]
) -> tuple[type[BaseModel] | None, FieldInfo | None]:
    """The model holding the last key of ``loc``, and that key's field (or None)."""
    model: type[BaseModel] | None = root
    for i, part in enumerate(loc):
        if model is None or not isinstance(part, str):
            return None, None
        info = model.model_fields.get(part)
        if i == len(loc) - 1:
            return model, info
        if info is None:
            return None, None
        model = _model_of(info.annotation)
    return None, None


def _fmt(value: float) -> str:
    return f"{value:g}"


def _range_text(info: FieldInfo) -> str:
    """The allowed range of a field, as written in messages and in the docs."""
    extra = info.json_schema_extra
    if isinstance(extra, dict) and "range" in extra:
        return str(extra["range"])
    if get_origin(info.annotation) is Literal:
        return "one of " + ", ".join(repr(c) for c in get_args(info.annotation))
    if info.annotation is bool:
        return "true or false"
    low = high = None
    for m in info.metadata:
        if isinstance(m, annotated_types.Gt):
            low = ("(", "> ", m.gt)
        elif isinstance(m, annotated_types.Ge):
            low = ("[", ">= ", m.ge)
        elif isinstance(m, annotated_types.Lt):
            high = (")", "< ", m.lt)
        elif isinstance(m, annotated_types.Le):
            high = ("]", "<= ", m.le)
    if low and high:
        return f"in {low[0]}{_fmt(low[2])}, {_fmt(high[2])}{high[0]}"
    if low:
        return f"{low[1]}{_fmt(low[2])}"
    if high:
        return f"{high[1]}{_fmt(high[2])}"
    return "any"


def _dotted(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text


def _got(value: Any) -> str:
    return f"got {value!r} of type {type(value).__name__}"


def format_error(root: type[BaseModel], err: Any) -> str:
    """One line, starting with the dotted key, for one pydantic error of model ``root``."""
    loc = tuple(err["loc"])
    kind = err["type"]
    value = err.get("input")
    ctx = err.get("ctx") or {}
    if kind == CHECK_ERROR:
        key = _dotted(loc)
        key = f"{key}.{ctx['key']}" if key else ctx["key"]
        return f"{key}: {ctx['text']}"
    key = _dotted(loc) or "(top level)"
    model, info = _field_at(root, loc)
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        text = _range_text(info) if info is not None else err["msg"]
        return f"{key}: must be {text} (got {value!r})"
    if kind == "extra_forbidden":
        allowed = ", ".join(model.model_fields) if model is not None else ""
        return f"{key}: unknown key (allowed here: {allowed})"
    if kind == "missing":
        return f"{key}: required key is missing"
    if kind == "finite_number":
        return f"{key}: must be a finite number (got {value!r})"
    if kind == "literal_error":
        return f"{key}: must be {_range_text(info)} (got {value!r})"
    messages = {
        "float_type": "must be a number",
        "int_type": "must be an integer",
        "bool_type": "must be true or false",
        "list_type": "must be a list",
        "model_type": "must be a mapping of keys",
        "dict_type": "must be a mapping of keys",
    }
    text = messages.get(kind, err["msg"])
    return f"{key}: {text} ({_got(value)})"


def _type_text(info: FieldInfo) -> str:
    annotation = info.annotation
    if get_origin(annotation) is Literal:
        return "str"
    if get_origin(annotation) is list:
        return "list of " + get_args(annotation)[0].__name__
    if _model_of(annotation) is not None:
        return "section or null"
    return getattr(annotation, "__name__", str(annotation))


def _default_text(info: FieldInfo) -> str:
    if info.is_required():
        return "required"
    value = info.get_default(call_default_factory=True)
    text = yaml.safe_dump(value, default_flow_style=True).strip()
    return f"`{text.removesuffix('...').strip()}`"


def _rows(model: type[BaseModel], prefix: str) -> list[tuple[str, ...]]:
    rows = []
    for name, info in model.model_fields.items():
        key = f"{prefix}{name}"
        sub = _model_of(info.annotation)
        if sub is not None and info.default is None:  # an optional section
            rows.append((key, _type_text(info), "`null`", "", info.description or ""))
            rows.extend(_rows(sub, f"{key}."))
        elif sub is not None:
            rows.extend(_rows(sub, f"{key}."))
        else:
            rows.append(
                (
                    key,
                    _type_text(info),
                    _default_text(info),
                    _range_text(info),
                    info.description or "",
                )
            )
    return rows


def reference_markdown(root: type[BaseModel]) -> str:
    """The configuration reference (``docs/config.md``), generated from the models."""
    lines = [
        "# Run configuration reference",
        "",
        "<!-- Generated from python/spinodal/config/model.py by",
        "     `python -m spinodal.config > docs/config.md`; do not edit. -->",
        "",
        "`spinodal run CONFIG.yaml` reads a YAML file of the sections below. Every key is",
        "optional: a missing key takes its default, and the defaults are the values of",
        "Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016). Quantities are in the paper's",
        "reduced units (k_b = 1, box length L = 1). Unknown keys and values of the wrong",
        "type (such as a number written as a string) are refused before any work, with a",
        "message naming the key; an int is accepted where a float is expected.",
        "The default heat bath is the time-scale thermostat at T0 = 0.8 with τ = 1, one",
        "point of the paper's grid; `quench` is absent by default.",
        "",
        "| key | type | default | allowed range | description |",
        "| --- | --- | --- | --- | --- |",
    ]
    for row in _rows(root, ""):
        cells = [f"`{row[0]}`", *row[1:]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += [
        "",
        "Checks that involve more than one key:",
        "",
        "- `thermostat.tau` must be > 0 when `thermostat.kind` is `timescale`; it is",
        "  ignored for `scaling` (ST) and `none` (PT).",
        "- every time in `output.snapshots` must lie in [0, `time.t_max`].",
        "- `eos.b`: the mean density ρ0 of the initial conditions must be below 1/b.",
        "",
        "Example (the PT run at T0 = 0.8 with snapshots):",
        "",
        "```yaml",
        "thermostat: {kind: none}",
        "quench: {T0: 0.8}",
        "output: {snapshots: [0.0, 5.0, 50.0]}",
        "```",
        "",
    ]
    return "\n".join(lines)
