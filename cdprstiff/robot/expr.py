"""Safe evaluation of the arithmetic expressions allowed in robot files (never ``eval``)."""

from __future__ import annotations

import ast
import math
import operator

_CONSTANTS = {"pi": math.pi, "e": math.e}
_FUNCTIONS = {
    "sqrt": math.sqrt,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "deg": math.radians,  # deg(60) is 60 degrees, in radians
}
_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}

ALLOWED = "numbers, + - * / ** ( ), pi, e, sqrt, sin, cos, tan, deg"
SHOWN = 80  # characters of an expression quoted in a message


class ExpressionError(ValueError):
    """The expression does not parse, uses something not allowed, or has no finite value."""


def evaluate(text: str) -> float:
    """Value of an arithmetic expression such as ``"cos(pi/3)"`` or ``"2.0e11"``.

    Only the names in ``ALLOWED`` are known; anything else raises ExpressionError (which
    quotes at most ``SHOWN`` characters of the text: its message is one line to read).
    """
    source, text = text, text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."
    try:
        tree = ast.parse(source.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        # ValueError: a NUL character; RecursionError, MemoryError: absurdly deep nesting
        raise ExpressionError(f"cannot parse expression {text!r}") from None
    try:
        value = _eval(tree.body, text)
    except RecursionError:
        raise ExpressionError(f"expression {text!r} is nested too deeply") from None
    except (ArithmeticError, ValueError) as exc:
        if isinstance(exc, ExpressionError):
            raise
        raise ExpressionError(f"expression {text!r} has no value ({exc})") from None
    if isinstance(value, complex) or not math.isfinite(value):
        raise ExpressionError(f"expression {text!r} is not a finite real number")
    return float(value)


def _eval(node: ast.AST, text: str) -> float:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ExpressionError(f"{node.value!r} is not a number in {text!r}")
        # float arithmetic throughout: exact integers would let 10**1000 escape as an int too
        # large for a float, and (9**9999)**9999 run for ever; OverflowError is caught above
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id in _CONSTANTS:
            return _CONSTANTS[node.id]
        raise ExpressionError(f"unknown name {node.id!r} in {text!r} (allowed: {ALLOWED})")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _eval(node.left, text), _eval(node.right, text)
        if isinstance(node.op, ast.Pow) and abs(right) > 1e4:
            raise ExpressionError(f"exponent too large in {text!r}")
        value = _BINARY[type(node.op)](left, right)
        if isinstance(value, complex):
            # (-8) ** (1/3): a complex number must not reach sqrt, sin, ...
            raise ExpressionError(f"expression {text!r} is not a real number")
        return value
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand, text))
    if isinstance(node, ast.Call):
        name = node.func.id if isinstance(node.func, ast.Name) else None
        if name not in _FUNCTIONS:
            raise ExpressionError(f"unknown function in {text!r} (allowed: {ALLOWED})")
        if len(node.args) != 1 or node.keywords:
            raise ExpressionError(f"{name}() takes exactly one argument in {text!r}")
        return _FUNCTIONS[name](_eval(node.args[0], text))
    raise ExpressionError(f"{text!r} is not allowed (allowed: {ALLOWED})")
