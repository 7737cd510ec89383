"""A function of floats written out as straight-line Python, recorded from its own operations.

dynamics.py walks a description's joints in loops, unpacking each joint's constants at every call.
For one description the operations on the inputs are always the same, so they can be recorded once:
the function is called with Recorded inputs, every +, -, *, /, unary minus and cos, sin, sqrt it
performs on them is noted with its operands in the order written, and the list is written out as
one Python function without loops, tuples of constants or attribute look-ups, compiled once.

The written function performs the same IEEE 754 operations on the same operands, so it returns the
same bits as the function recorded (and as its C twin). What the recording leaves out are operations
whose result is known exactly beforehand: one on two constants (done while recording, by the same
operation), one repeated on the same operands (its first result is kept), x * 1.0, x / 1.0, x - 0.0,
x + -0.0 and -0.0 + x (each equal to x for every double, signed zeros, infinities and NaN included),
and one whose result nothing reads. The functions called (cos, sin, sqrt) are called where first
recorded, even when nothing reads the result, so an argument out of their domain raises as it did
(a call repeated on the same value, such as the disturbance's sin(w t) of joints with the same
frequency, is made once: the same double, or the same error at the same first point).

A comparison of a recorded value (the Cholesky factorisation's `not s > 0.0`) is taken to hold
while recording and is checked in the written function at the same point: where it does not hold,
the written function returns what the recorded function itself returns for the same arguments (so
NotPositiveDefinite is raised as before, with the same pivot). Any other use of a recorded value in
control flow (bool(), ==, float()) is refused with TypeError while recording.

Only numbers reach the written code: each constant as the repr of a finite float (which reads back
to the same double) or bound by name, every name generated here.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

#: The deepest a single-use value is nested into the expression that reads it before it gets a name
#: of its own (Python's parser refuses expressions nested much deeper than 200).
MAX_NESTING = 40

_SYMBOLS = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
_CALLS = ("cos", "sin", "sqrt")


class Recorded:
    """A value of the function being recorded: an input or the result of an operation on one."""

    __slots__ = ("recording", "index")

    def __init__(self, recording: Recording, index: int) -> None:
        self.recording, self.index = recording, index

    def __add__(self, other): return self.recording.operation("add", self, other)
    def __radd__(self, other): return self.recording.operation("add", other, self)
    def __sub__(self, other): return self.recording.operation("sub", self, other)
    def __rsub__(self, other): return self.recording.operation("sub", other, self)
    def __mul__(self, other): return self.recording.operation("mul", self, other)
    def __rmul__(self, other): return self.recording.operation("mul", other, self)
    def __truediv__(self, other): return self.recording.operation("div", self, other)
    def __rtruediv__(self, other): return self.recording.operation("div", other, self)
    def __neg__(self): return self.recording.operation("neg", self)
    def __pos__(self): return self

    def __gt__(self, other): return self.recording.check(">", self, other)
    def __lt__(self, other): return self.recording.check("<", self, other)
    def __ge__(self, other): return self.recording.check(">=", self, other)
    def __le__(self, other): return self.recording.check("<=", self, other)

    def _refused(self, *_args):
        raise TypeError("a recorded value cannot steer the function recorded (only >, <, >=, <= are checked)")

    __bool__ = __float__ = __int__ = __index__ = __eq__ = __ne__ = _refused
    __hash__ = None                                  # type: ignore[assignment]


def _is_constant(value: Any) -> bool:
    return type(value) in (float, int)


def _constant_key(value: float | int) -> tuple:
    return ("float", value.hex()) if type(value) is float else ("int", value)


def _is(value: Any, constant: float) -> bool:
    """value is the float constant `constant`, its sign of zero included."""
    return _is_constant(value) and value == constant and math.copysign(1.0, value) == math.copysign(1.0, constant)


class Recording:
    """The operations of one call, in the order performed; also the `functions` (cos, sin, sqrt)
    that dynamics.py calls."""

    def __init__(self) -> None:
        self.operations: list[tuple] = []            # (kind, operand, ...): an input's operand is its index
        self.checks: list[tuple[int, str, Any, Any]] = []   # (operations before it, comparison, left, right)
        self._known: dict[tuple, Recorded] = {}

    def input(self) -> Recorded:
        self.operations.append(("input",))
        return Recorded(self, len(self.operations) - 1)

    def _key(self, value: Any) -> tuple:
        if isinstance(value, Recorded):
            if value.recording is not self:
                raise TypeError("a value of another recording")
            return ("value", value.index)
        if not _is_constant(value):
            raise TypeError(f"cannot record an operation on {type(value).__name__}")
        return _constant_key(value)

    def operation(self, kind: str, *operands: Any) -> Recorded | float:
        keys = tuple(self._key(operand) for operand in operands)
        if len(operands) == 2:
            left, right = operands
            if (kind == "mul" and _is(right, 1.0)) or (kind == "div" and _is(right, 1.0)) \
                    or (kind == "sub" and _is(right, 0.0)) or (kind == "add" and _is(right, -0.0)):
                return left
            if (kind == "mul" and _is(left, 1.0)) or (kind == "add" and _is(left, -0.0)):
                return right
        known = self._known.get((kind, *keys))
        if known is None:
            self.operations.append((kind, *operands))
            known = self._known[(kind, *keys)] = Recorded(self, len(self.operations) - 1)
        return known

    def _call(self, name: str, value: Any) -> Recorded | float:
        if _is_constant(value):
            return getattr(math, name)(value)
        key = (name, self._key(value))
        known = self._known.get(key)                  # the same function of the same value: its first result
        if known is None:
            self.operations.append((name, value))     # performed where first recorded, never dropped
            known = self._known[key] = Recorded(self, len(self.operations) - 1)
        return known

    def cos(self, value: Any) -> Recorded | float:
        return self._call("cos", value)

    def sin(self, value: Any) -> Recorded | float:
        return self._call("sin", value)

    def sqrt(self, value: Any) -> Recorded | float:
        return self._call("sqrt", value)

    def check(self, comparison: str, left: Any, right: Any) -> bool:
        self._key(left), self._key(right)
        self.checks.append((len(self.operations), comparison, left, right))
        return True


def exact_key(value: Any) -> Any:
    """value (nested tuples and lists of floats, ints, bools, strings) as a key that tells every double
    apart bit for bit (0.0 from -0.0, which == and hash take as equal)."""
    if isinstance(value, (tuple, list)):
        return tuple(exact_key(item) for item in value)
    return value.hex() if type(value) is float else value


#: An argument's shape: None (one float), k (a sequence of k floats) or (k, l) (k sequences of l).
Shape = None | int | tuple[int, int]


def _inputs(recording: Recording, shape: Shape) -> Any:
    if shape is None:
        return recording.input()
    if isinstance(shape, int):
        return [recording.input() for _ in range(shape)]
    rows, columns = shape
    return [[recording.input() for _ in range(columns)] for _ in range(rows)]


def _leaves(structure: Any) -> list:
    if isinstance(structure, (list, tuple)):
        return [leaf for item in structure for leaf in _leaves(item)]
    return [structure]


def straight_line(function: Callable[..., Any], shapes: Sequence[Shape], name: str) -> Callable[..., Any]:
    """`function(*arguments, functions=...)` as compiled straight-line code for arguments of these
    shapes: the same results, bit for bit (see the module's docstring). `function` must take its
    cos, sin and sqrt from its keyword argument `functions` (math by default)."""
    recording = Recording()
    arguments = [_inputs(recording, shape) for shape in shapes]
    result = function(*arguments, functions=recording)
    return _Writer(recording, arguments, result, function, name).compiled()


class _Writer:
    """The Python text of a recording: each value named, or nested into the one expression that reads it."""

    def __init__(self, recording: Recording, arguments: list, result: Any, function: Callable, name: str):
        self.recording, self.arguments, self.result, self.name = recording, arguments, result, name
        self.namespace: dict[str, Any] = {"_recorded": function, "cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
        operations = recording.operations
        count = len(operations)
        self.end = float(count + 1)               # the return statement's place; a check's is position - 0.5
        outputs = [value.index for value in _leaves(result) if isinstance(value, Recorded)]
        checked = {value.index for _, _, left, right in recording.checks for value in (left, right)
                   if isinstance(value, Recorded)}
        # live: read by the result or a check, or a call (always performed)
        live = [False] * count
        stack = outputs + list(checked) + [i for i, operation in enumerate(operations) if operation[0] in _CALLS]
        while stack:
            index = stack.pop()
            if not live[index]:
                live[index] = True
                stack += [v.index for v in operations[index][1:] if isinstance(v, Recorded)]
        readers: list[list[float]] = [[] for _ in range(count)]
        for index, operation in enumerate(operations):
            if live[index]:
                for operand in operation[1:]:
                    if isinstance(operand, Recorded):
                        readers[operand.index].append(index)
        for index in outputs:
            readers[index].append(self.end)
        for position, _, left, right in recording.checks:
            for value in (left, right):
                if isinstance(value, Recorded):
                    readers[value.index].append(position - 0.5)
        # named: an input, or read more than once (or never), a call, checked, or nested too deep
        depth = [0] * count
        named = [False] * count
        for index, operation in enumerate(operations):
            if not live[index]:
                continue
            if operation[0] == "input":
                named[index] = True
                continue
            nested = [depth[v.index] for v in operation[1:] if isinstance(v, Recorded) and not named[v.index]]
            depth[index] = 1 + max(nested, default=0)
            named[index] = (len(readers[index]) != 1 or operation[0] in _CALLS or index in checked
                            or depth[index] > MAX_NESTING)
        # the statement in which a value is read: its reader's, or for a nested reader that one's
        statement = [float(i) for i in range(count)]
        for index in range(count - 1, -1, -1):
            if live[index] and not named[index]:
                reader = readers[index][0]
                statement[index] = reader if not isinstance(reader, int) or named[reader] else statement[reader]
        # where each named value, an input's too, is read for the last time (its name is free after that
        # statement: fewer local variables, which Python indexes with one byte up to 256)
        self.last_read = {}
        for index in range(count):
            if live[index] and named[index]:
                self.last_read[index] = max((statement[r] if isinstance(r, int) else r for r in readers[index]),
                                            default=float(index))
        self.live, self.named = live, named

    def _constant(self, value: float | int) -> str:
        if type(value) is float and not math.isfinite(value):
            name = f"_k{len(self.namespace)}"
            self.namespace[name] = value
            return name
        text = repr(value)
        return f"({text})" if text.startswith("-") else text

    def _operand(self, value: Any) -> str:
        return self.text[value.index] if isinstance(value, Recorded) else self._constant(value)

    def _written(self, structure: Any) -> str:
        if isinstance(structure, list):
            return "[" + ", ".join(self._written(item) for item in structure) + "]"
        if isinstance(structure, tuple):
            return "(" + "".join(self._written(item) + ", " for item in structure) + ")"
        return self._operand(structure)

    def compiled(self) -> Callable[..., Any]:
        operations = self.recording.operations
        self.text: dict[int, str] = {}
        parameters = ", ".join(f"a{k}" for k in range(len(self.arguments)))
        lines = [f"def {self.name}({parameters}):"]
        for k, argument in enumerate(self.arguments):
            for value in _leaves(argument):              # an input nothing reads: unpacked into _
                self.text[value.index] = f"i{value.index}" if self.live[value.index] else "_"
            if isinstance(argument, Recorded):
                lines.append(f"    i{argument.index} = a{k}")
            else:
                target = ", ".join(self._written(tuple(row)) if isinstance(row, list) else self._operand(row)
                                   for row in argument)
                lines.append(f"    {target}, = a{k}")
        fallback = f"return _recorded({parameters})"
        freed_after: dict[float, list[int]] = {}
        for index, key in self.last_read.items():
            freed_after.setdefault(key, []).append(index)
        free: list[str] = []
        names = 0

        def release(key: float) -> None:
            free.extend(self.text[index] for index in freed_after.pop(key, []))

        checks = list(self.recording.checks)
        for index, operation in enumerate(operations):
            while checks and checks[0][0] <= index:
                position, comparison, left, right = checks.pop(0)
                lines.append(f"    if not {self._operand(left)} {comparison} {self._operand(right)}: {fallback}")
                release(position - 0.5)
            kind = operation[0]
            if not self.live[index] or kind == "input":
                continue
            if kind in _CALLS:
                expression = f"{kind}({self._operand(operation[1])})"
            elif kind == "neg":
                expression = f"(-{self._operand(operation[1])})"
            else:
                expression = f"({self._operand(operation[1])} {_SYMBOLS[kind]} {self._operand(operation[2])})"
            if not self.named[index]:
                self.text[index] = expression
                continue
            read_here = freed_after.pop(float(index), [])      # read for the last time right here
            unread = index in read_here                          # never read (a call's unused result)
            free.extend(self.text[i] for i in read_here if i != index)
            if free:
                name = free.pop()
            else:
                name, names = f"v{names}", names + 1
            self.text[index] = name
            lines.append(f"    {name} = {expression}")
            if unread:
                free.append(name)
        for _, comparison, left, right in checks:
            lines.append(f"    if not {self._operand(left)} {comparison} {self._operand(right)}: {fallback}")
        lines.append(f"    return {self._written(self.result)}")
        source = "\n".join(lines) + "\n"
        exec(compile(source, f"<straight-line {self.name}>", "exec"), self.namespace)
        compiled = self.namespace[self.name]
        compiled.source = source
        return compiled
