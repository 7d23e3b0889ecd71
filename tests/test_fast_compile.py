"""`tisph.fast_compile` keeps Taichi's source excerpts: each one is the text Taichi itself makes."""
import pytest
import taichi as ti
from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
from taichi.lang.exception import TaichiCompilationError

from tisph import fast_compile
from tisph.solver import Solver

out = ti.field(ti.f64, 8)


@ti.func
def _twice(a):
    b = a
    if b > 1.0:
        b = (b
             + 2.0 * a)  # a node over two lines
    return b


@ti.kernel
def _kernel(n: ti.i32):
    for i in range(n):
        j = 0
        while j < 2:
            out[i] += _twice(ti.cast(i, ti.f64)) + _twice(
                1.0)
            j += 1


@ti.kernel
def _broken():
    out[0] = ti.no_such_function()


@pytest.fixture
def checked(monkeypatch):
    """Every excerpt the kept one returns, against Taichi's own made afresh: the mismatches."""
    kept = ASTTransformerContext.get_pos_info
    assert fast_compile.install() and hasattr(kept, "original")
    mismatches, calls = [], []

    def both(self, node):
        text = kept(self, node)
        calls.append(node)
        if text != kept.original(self, node):
            mismatches.append((self.file, node.lineno, type(node).__name__))
        return text

    monkeypatch.setattr(ASTTransformerContext, "get_pos_info", both)
    return mismatches, calls


def test_kept_excerpts_equal_taichis_own(checked, small_settings):
    """A kernel with a ti.func inlined twice, loops, branches and multi-line nodes, and a
    new solver's force pass and step: every node's excerpt, the kept and the fresh."""
    mismatches, calls = checked
    _kernel(3)
    Solver(small_settings(physics={"kernel": "cubic"})).step()
    assert len(calls) > 1000 and mismatches == []


def test_a_compile_error_quotes_the_file_line_and_code(monkeypatch):
    with pytest.raises(TaichiCompilationError) as kept:
        _broken()
    monkeypatch.setattr(ASTTransformerContext, "get_pos_info", ASTTransformerContext.get_pos_info.original)
    with pytest.raises(TaichiCompilationError) as fresh:
        _broken()
    message = str(kept.value)
    assert "test_fast_compile.py" in message and "no_such_function" in message and "^" in message
    assert message == str(fresh.value)


def test_kept_source_lines_equal_inspects():
    """The source lines and file Taichi reads for a function, and its re-filled lines."""
    import inspect
    import textwrap

    from taichi.lang import _wrap_inspect, kernel_impl

    from tisph.models import density_diffusion, eos, kernels, viscosity

    assert fast_compile.install()
    functions = [obj.func.func for module in (kernels, eos, viscosity, density_diffusion)
                 for obj in vars(module).values() if inspect.isfunction(getattr(getattr(obj, "func", None), "func", None))]
    assert len(functions) >= 8
    for f in functions + functions:  # the second time from what was kept
        assert kernel_impl.getsourcelines(f) == _wrap_inspect.getsourcelines(f)
        assert kernel_impl.getsourcefile(f) == _wrap_inspect.getsourcefile(f)
        for line in kernel_impl.getsourcelines(f)[0] + ["\tx = 1  # a tab"]:
            assert kernel_impl.textwrap.fill(line, tabsize=4, width=9999) == textwrap.fill(line, tabsize=4, width=9999)
    assert kernel_impl.textwrap.dedent("  a\n  b") == "a\nb"
