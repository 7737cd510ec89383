"""Start values of a scenario checked against an FMU's model description, and declared ranges as text."""
from __future__ import annotations

import math
import re

from armcosim.master.adapter import FLOAT_TYPES, INTEGER_RANGES
from armcosim.master.scenario import ScenarioError


def check_value(variable, value, where: str) -> None:
    """Type and declared-range check of one start value against the model description (a port or
    an fmpy variable of FMI 2.0 or 3.0)."""
    kind = variable.type
    integer = kind in INTEGER_RANGES or kind == "Integer"
    def allowed() -> str:         # written only for a refusal: a sweep checks values run by run
        return f"allowed range {declared_range(variable)}"

    if kind in FLOAT_TYPES:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where}: {value!r} is not a number; {allowed()}")
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: {value!r} is not finite; {allowed()}")
    elif integer:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where}: {value!r} is not an integer; {allowed()}")
        low, high = INTEGER_RANGES.get(kind, INTEGER_RANGES["Int32"])
        if not low <= value <= high:
            what = "the 32-bit range of an FMI Integer" if kind == "Integer" else f"the range of an FMI 3.0 {kind}"
            raise ScenarioError(f"{where}: {value} is outside {what}; {allowed()}")
    elif kind == "Boolean":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: {value!r} is not true or false")
        return
    elif kind == "String":
        if not isinstance(value, str):
            raise ScenarioError(f"{where}: {value!r} is not a string")
        return
    elif kind == "Binary":
        if not isinstance(value, str) or len(value) % 2 or any(c not in "0123456789abcdefABCDEF" for c in value):
            raise ScenarioError(f"{where}: {value!r} is not a Binary value: give its bytes as hexadecimal text, "
                                "e.g. \"0a1b\"")
        return
    elif kind == "Enumeration":
        items = {int(item.value): item.name for item in variable.declaredType.items} if variable.declaredType else {}
        if isinstance(value, bool) or not isinstance(value, int) or (items and value not in items):
            known = ", ".join(f"{number} ({name})" for number, name in items.items())
            raise ScenarioError(f"{where}: {value!r} is not an item of {variable.declaredType.name}: {known}")
        return
    else:
        raise ScenarioError(f"{where}: {kind} parameters are not supported")
    low = float(variable.min) if variable.min is not None else -math.inf
    high = float(variable.max) if variable.max is not None else math.inf
    if not low <= value <= high:
        joint = _JOINT.search(variable.description or "")        # a robot FMU's joint element names its joint
        raise ScenarioError(f"{where}{f' ({joint.group(1)})' if joint else ''}: {value!r} is outside the {allowed()} "
                            "that the FMU declares")


#: "(joint 2, elbow_joint)" in a robot FMU's variable description (robot_model/joint_labels.py).
_JOINT = re.compile(r"\((joint \d+, [^)]*)\)")


def declared_range(variable) -> str:
    """The declared [min, max] as interval text; a bound declared as the double next to a short
    number is shown as that number, open: [1.0000000000000002, 2] is the same set of doubles as
    (1, 2] (armcosim FMUs declare open bounds so, fmu_support/slave_base.py)."""
    integer = variable.type in INTEGER_RANGES or variable.type == "Integer"
    low = float(variable.min) if variable.min is not None else -math.inf
    high = float(variable.max) if variable.max is not None else math.inf
    low_text, low_open = _bound_text(low, -math.inf, integer)
    high_text, high_open = _bound_text(high, math.inf, integer)
    return f"{'(' if low_open else '['}{low_text}, {high_text}{')' if high_open else ']'}"


def _bound_text(bound: float, outward: float, integer: bool) -> tuple[str, bool]:
    if math.isinf(bound):
        return ("inf" if bound > 0 else "-inf"), True
    if integer:
        return str(int(bound)), False
    neighbour = math.nextafter(bound, outward)
    if len(_short(neighbour)) < len(_short(bound)):
        return _short(neighbour), True
    return _short(bound), False


def _short(x: float) -> str:
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text
