"""Number expressions in a config: ``pi/2``, ``2*pi``, ``1e-4`` -- a small safe evaluator."""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable
from typing import Any

from ..errors import ConfigError

# --------------------------------------------------------------------------------------------
# numbers that may be written as expressions of pi ("-0.65*pi", "pi/6")
_BINOPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}


def _eval_expr(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        v = _eval_expr(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval_expr(node.left), _eval_expr(node.right))
    raise ValueError("only numbers, pi, + - * / ** and parentheses are allowed")


#: Longest accepted number expression: a guard against pathological input, not a style rule.
MAX_EXPRESSION_LENGTH = 200


def parse_number(value: Any, field: str) -> float:
    """A finite float from a YAML number or an expression such as ``-0.65*pi``."""
    if isinstance(value, bool):
        raise ConfigError(f"{field}: expected a number, got the boolean {value!r}", fields=[field])
    if isinstance(value, int | float):
        try:
            out = float(value)
        except OverflowError:
            raise ConfigError(f"{field}: {value!r} is too large", fields=[field]) from None
    elif isinstance(value, str):
        text = value.strip()
        if len(text) > MAX_EXPRESSION_LENGTH:
            raise ConfigError(
                f"{field}: the expression {text[:40]!r}... is longer than "
                f"{MAX_EXPRESSION_LENGTH} characters",
                fields=[field],
            )
        try:
            out = _eval_expr(ast.parse(text, mode="eval").body)
            if not isinstance(out, float):  # e.g. (-1)**0.5 is complex
                raise ValueError("the result is not a real number")
        except (
            SyntaxError,
            ValueError,
            TypeError,
            ZeroDivisionError,
            OverflowError,
            RecursionError,
            MemoryError,
        ) as exc:
            raise ConfigError(
                f"{field}: cannot read {value!r} as a number ({exc}); write a number or an "
                "expression of pi such as '-0.65*pi'",
                fields=[field],
            ) from None
    else:
        raise ConfigError(
            f"{field}: expected a number, got {type(value).__name__} {value!r}", fields=[field]
        )
    if not math.isfinite(out):
        raise ConfigError(f"{field}: must be finite, got {value!r}", fields=[field])
    return out
