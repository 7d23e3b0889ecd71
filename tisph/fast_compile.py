"""Faster kernel compilation on Taichi 1.7: the source text Taichi reads, made once per process.

Taichi's Python front end formats, for every statement and expression it compiles, the
excerpt its error messages quote (file, line, the code wrapped at 80 columns and a line
of carets under the node: `ASTTransformerContext.get_pos_info`).  It does so eagerly,
whether an error comes or not, and again for every call site a `ti.func` is inlined at and
for every solver that compiles the same kernels: on a small solver's warm-up that was
1.7 of 6.0 s (cProfile, 2026-12-17).  The excerpt depends only on the node's place in its
source file, so `install` keeps each one; the text, and with it every message and the
compiled code, is the same as before.

Likewise Taichi reads each function's source lines (`inspect.getsourcelines`) and re-fills
every line with `textwrap.fill` each time it compiles the function: about 0.3 s of a small
solver's warm-up.  Both are pure functions of the function and the line, so they are kept.

Measured (2026-12-17, 2-core VM, offline cache warm; 3 processes of 3 small solvers each,
interleaved with as many without): a warm-up (build, measure, a step, a fused launch) took
2.0-2.9 s with this module, 3.0-4.3 s without.
"""
from __future__ import annotations

import ast
import functools
import textwrap

_installed = False


def _node_key(ctx, node: ast.AST) -> tuple:
    """Everything `get_pos_info` reads: the function's file, name, line offset and indent,
    the node's kind and columns, and the source lines it quotes (a multi-line For, While,
    If or def quotes up to its body's first line)."""
    first, last = node.lineno, node.end_lineno
    if first != last and type(node).__name__ in ("For", "While", "FunctionDef", "If"):
        last = max(node.body[0].lineno - 1, first)
    return (ctx.file, ctx.func.func.__name__, ctx.lineno_offset, ctx.indent, type(node).__name__,
            node.lineno, node.end_lineno, node.col_offset, node.end_col_offset, tuple(ctx.src[first - 1:last]))


class _Textwrap:
    """`textwrap` as Taichi's kernel_impl sees it, `fill` kept per (line, options)."""
    fill = staticmethod(functools.lru_cache(maxsize=None)(textwrap.fill))

    def __getattr__(self, name):
        return getattr(textwrap, name)


def install() -> bool:
    """Keep Taichi 1.7's source excerpts (`get_pos_info`), source lines and re-filled lines;
    False, and nothing changed, on another Taichi."""
    global _installed
    if _installed:
        return True
    try:
        import taichi
        from taichi.lang import kernel_impl
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
    except ImportError:
        return False
    if tuple(taichi.__version__[:2]) != (1, 7) or not all(
            hasattr(kernel_impl, name) for name in ("getsourcelines", "getsourcefile", "textwrap")) or \
            not hasattr(ASTTransformerContext, "get_pos_info"):
        return False
    original = ASTTransformerContext.get_pos_info
    excerpts: dict = {}

    def get_pos_info(self, node):
        key = _node_key(self, node)
        text = excerpts.get(key)
        if text is None:
            text = excerpts[key] = original(self, node)
        return text

    get_pos_info.original = original
    ASTTransformerContext.get_pos_info = get_pos_info
    kernel_impl.getsourcelines = functools.lru_cache(maxsize=None)(kernel_impl.getsourcelines)
    kernel_impl.getsourcefile = functools.lru_cache(maxsize=None)(kernel_impl.getsourcefile)
    kernel_impl.textwrap = _Textwrap()
    _installed = True
    return True
