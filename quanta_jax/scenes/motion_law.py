"""Motion laws of wall groups: arithmetic expressions of the time ``t`` written in a scene.

A wall group's ``[groups.motion]`` gives its displacement ``x``, ``y`` [m] and rotation
``theta`` [rad] about ``centre`` as expressions such as ``"0.5 * stroke * sin(2 * pi * t /
period) * tanh(t / ramp)**2"``.  The names they use besides ``t`` and ``pi`` are the
motion's ``parameters``, which enter the parameter pytree (``Params.wall_motion``), so
``jax.grad`` and ``jax.vmap`` reach them (the stroke of a wavemaker, the period of a
sloshing tank).  An expression is parsed once, checked against a small grammar (numbers,
names, + - * / **, comparisons, and the functions of :data:`FUNCTIONS`) and evaluated with
``jax.numpy``, so velocity and acceleration follow by differentiating in t.
"""
from __future__ import annotations

import ast
import math
import operator

import jax.numpy as jnp

FUNCTIONS = {"sin": jnp.sin, "cos": jnp.cos, "tan": jnp.tan, "sinh": jnp.sinh,
             "cosh": jnp.cosh, "tanh": jnp.tanh, "exp": jnp.exp, "log": jnp.log,
             "sqrt": jnp.sqrt, "abs": jnp.abs, "min": jnp.minimum, "max": jnp.maximum,
             "where": jnp.where}
_ARITY = {"min": 2, "max": 2, "where": 3}
CONSTANTS = {"pi": math.pi}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
            ast.GtE: operator.ge}


class MotionLawError(ValueError):
    """An expression outside the grammar, or a name it does not know."""


def parse_law(text: str, names) -> ast.Expression:
    """The syntax tree of ``text``, checked: only the grammar above and the ``names``
    (besides ``t``, ``pi`` and the functions).  Raises :class:`MotionLawError` saying what
    is wrong and what is allowed."""
    if not isinstance(text, str):
        raise MotionLawError(f"must be an expression in quotes, e.g. \"0.1 * sin(t)\", got "
                             f"{text!r}")
    try:
        tree = ast.parse(text.strip() or "0", mode="eval")
    except SyntaxError as err:
        raise MotionLawError(f"{text!r} is not an expression ({err.msg})") from None
    known = set(names) | {"t"} | set(CONSTANTS)
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            fn = node.func.id if isinstance(node.func, ast.Name) else None
            if fn not in FUNCTIONS:
                raise MotionLawError(f"{text!r} calls {ast.unparse(node.func)!r}; the "
                                     f"functions are {', '.join(FUNCTIONS)}")
            if len(node.args) != _ARITY.get(fn, 1) or node.keywords:
                raise MotionLawError(f"{text!r}: {fn} takes {_ARITY.get(fn, 1)} argument(s)")
        elif isinstance(node, ast.Name):
            if node.id not in known and node.id not in FUNCTIONS:
                raise MotionLawError(
                    f"{text!r} uses {node.id!r}, which is neither t, pi nor a parameter: add "
                    f"it to the motion's parameters (now: {', '.join(names) or 'none'})")
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise MotionLawError(f"{text!r} holds {node.value!r}: only numbers")
        elif isinstance(node, ast.Compare):
            if len(node.ops) != 1 or type(node.ops[0]) not in _COMPARE:
                raise MotionLawError(f"{text!r}: comparisons are one of < <= > >= "
                                     "between two terms (inside where(...))")
        elif isinstance(node, (ast.BinOp, ast.UnaryOp)):
            op = type(node.op)
            if op not in _BINARY and op not in _UNARY:
                raise MotionLawError(f"{text!r}: operator {ast.unparse(node)!r} is not one "
                                     "of + - * / **")
        elif not isinstance(node, (ast.Expression, ast.Load) + tuple(_BINARY)
                            + tuple(_UNARY) + tuple(_COMPARE)):
            raise MotionLawError(f"{text!r}: {type(node).__name__} is not allowed (numbers, "
                                 "names, + - * / **, comparisons and functions only)")
    return tree


def compile_law(text: str, names):
    """``law(t, parameters) -> value``: the checked expression ``text`` evaluated with
    jax.numpy (``parameters`` a dict holding ``names``)."""
    tree = parse_law(text, names)

    def evaluate(node, t, p):
        if isinstance(node, ast.Expression):
            return evaluate(node.body, t, p)
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return t if node.id == "t" else CONSTANTS.get(node.id, p.get(node.id))
        if isinstance(node, ast.BinOp):
            return _BINARY[type(node.op)](evaluate(node.left, t, p), evaluate(node.right, t, p))
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](evaluate(node.operand, t, p))
        if isinstance(node, ast.Compare):
            return _COMPARE[type(node.ops[0])](evaluate(node.left, t, p),
                                               evaluate(node.comparators[0], t, p))
        return FUNCTIONS[node.func.id](*(evaluate(a, t, p) for a in node.args))

    def law(t, parameters):
        # a constant law still has the shape and type of t (for jvp in t)
        return evaluate(tree, t, parameters) + 0.0 * t

    return law
