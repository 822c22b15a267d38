"""The plan's bits folded before typing: a switched-off term is never typed, lowered or optimized.

A lighting kernel tests its plan as `(features & SPOT) != 0`, with
`features` a literal argument (shading/variants.py). Numba types that
expression as a plain int and leaves the branch to LLVM, which removes
the dead code only at the very end: every variant was typed, analysed by
the parallel passes and lowered whole, the diffuse-only plan as long as
the full one. Numba's own dead-branch pruning knows a literal argument's
type, not its value. This pass, run after the inliner (the helpers'
`inline="always"` bodies are in the kernel by then), replaces every
`&`, `|`, `==`, `!=` and `not` whose operands are all known integers
(the literal argument, module constants, other folded values) with its
value, and lets Numba's pruning drop the branches those decide, again
until nothing more folds.

What a variant computes does not change, since only branches whose
condition is a constant go, the ones LLVM removed anyway: the Phong pixel
kernel's frames are bit-identical with and without the pass (four plans,
the teapot at 1920x1080), and a reduced plan compiles in less time (the
diffuse-only pixel kernel 2.8 instead of 3.4 s; the test suite's lighting
kernels a tenth less in all). Numba's disk cache keys a kernel by its own
source, not by its pipeline: after a change here, clear the cache.
"""

from __future__ import annotations

import operator

from numba.core import ir, types
from numba.core.analysis import dead_branch_prune
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.ir_utils import build_definitions
from numba.core.untyped_passes import InlineInlinables

_FOLDABLE = {operator.and_, operator.or_, operator.eq, operator.ne}


class _Unknown(Exception):
    pass


def _value(func_ir, var, args):
    """The int or bool that var always holds, or _Unknown."""
    try:
        found = func_ir.get_definition(var)
    except KeyError:        # defined more than once (before SSA) or not at all
        raise _Unknown from None
    if isinstance(found, ir.Arg):
        arg = args[found.index] if found.index < len(args) else None
        if isinstance(arg, types.IntegerLiteral):
            return arg.literal_value
        raise _Unknown
    if isinstance(found, (ir.Const, ir.Global, ir.FreeVar)) and type(found.value) in (int, bool):
        return found.value
    raise _Unknown


def _folded(func_ir, expr, args):
    if expr.op == "binop" and expr.fn in _FOLDABLE:
        return expr.fn(_value(func_ir, expr.lhs, args), _value(func_ir, expr.rhs, args))
    if expr.op == "unary" and expr.fn is operator.not_:
        return not _value(func_ir, expr.value, args)
    raise _Unknown


def fold_bits(func_ir, args) -> int:
    """Fold known integer expressions into constants; the number folded."""
    count = 0
    for block in func_ir.blocks.values():
        for stmt in block.body:
            if not (isinstance(stmt, ir.Assign) and isinstance(stmt.value, ir.Expr)):
                continue
            try:
                value = _folded(func_ir, stmt.value, args)
            except _Unknown:
                continue
            const = ir.Const(value, loc=stmt.loc)
            # FunctionIR keeps its definitions in a private dict, and Numba's own passes edit it
            # in place too; tests/shading/test_folding.py fails if that changes.
            definitions = func_ir._definitions[stmt.target.name]
            definitions[:] = [const if d is stmt.value else d for d in definitions]
            stmt.value = const
            count += 1
    return count


def _branches(func_ir) -> int:
    return sum(isinstance(block.body[-1], ir.Branch) for block in func_ir.blocks.values())


@register_pass(mutates_CFG=True, analysis_only=False)
class FoldPlanBits(FunctionPass):
    _name = "scanshade_fold_plan_bits"

    def __init__(self):     # abstract in FunctionPass
        FunctionPass.__init__(self)

    def run_pass(self, state):
        changed = False
        while True:
            folded = fold_bits(state.func_ir, state.args)
            branches = _branches(state.func_ir)
            dead_branch_prune(state.func_ir, state.args)
            if not folded and _branches(state.func_ir) == branches:
                return changed
            # A pruned block's assignments are gone: a variable it and a live block both assigned
            # now has one definition, and may fold in the next round.
            state.func_ir._definitions = build_definitions(state.func_ir.blocks)
            changed = True


class PlanCompiler(CompilerBase):
    """Numba's nopython pipeline with FoldPlanBits after the inliner."""

    def define_pipelines(self):
        pm = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.add_pass_after(FoldPlanBits, InlineInlinables)
        pm.finalize()
        return [pm]
