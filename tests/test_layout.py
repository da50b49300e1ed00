"""The package layout: old module paths still work, warn once, and the layers hold."""
import importlib
import subprocess
import sys
import textwrap

import pytest

from basalseis import _moved


def _fresh(code):
    """Run ``code`` in a fresh interpreter (a clean sys.modules) with DeprecationWarnings shown."""
    result = subprocess.run([sys.executable, "-W", "always::DeprecationWarning", "-c", textwrap.dedent(code)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout, result.stderr


@pytest.mark.parametrize("old", sorted(_moved.MOVED))
def test_an_old_module_path_imports_the_new_module_and_warns_once(old):
    new = _moved.MOVED[old][0]
    name = old.rsplit(".", 1)[1]
    out, err = _fresh(f"""
        import importlib
        new = importlib.import_module({new!r})
        import {old} as first
        import {old} as again
        import basalseis
        by_attribute = getattr(basalseis, {name!r})
        public = [n for n in getattr(new, "__all__", []) if not n.startswith("_")]
        assert public, "new module has no __all__"
        assert all(getattr(first, n) is getattr(new, n) for n in public)
        assert by_attribute is first
        print("ok")
    """)
    assert out.strip() == "ok"
    assert err.count("DeprecationWarning") == 1, err
    assert f"{old} has moved to {new}" in err


def test_the_old_callable_modules_still_call_and_warn():
    out, err = _fresh("""
        import basalseis
        import basalseis.regimes.sweep as sweep_module
        import basalseis.analysis.rheology as rheology_module
        assert not callable(sweep_module) and not callable(rheology_module)
        assert callable(basalseis.rheology) and callable(basalseis.sweep)
        try:
            basalseis.rheology(42)
        except TypeError as exc:
            assert "run must be" in str(exc), exc
        print("ok")
    """)
    assert out.strip() == "ok"
    assert "calling the module basalseis.rheology is deprecated" in err


def test_names_the_old_rheology_module_held_are_still_there():
    out, _ = _fresh("""
        import basalseis.rheology as old
        from basalseis.dem import coarse_grain
        assert old.snapshot is coarse_grain.snapshot and old.grid is coarse_grain.grid
        assert old.kernel_weight is coarse_grain.kernel_weight
        from basalseis.fluid import Fluid, dimensionless_numbers
        from basalseis.scenes import CHUTE_FLUID_MESSAGE, build, shear_cell
        print("ok")
    """)
    assert out.strip() == "ok"


def test_the_fluid_kernels_old_names_forward_with_a_warning():
    from basalseis.dem import fluid, fluid_kernels

    with pytest.warns(DeprecationWarning, match="fluid_kernels"):
        assert fluid.fluid_step is fluid_kernels.fluid_step
    with pytest.raises(AttributeError):
        fluid.no_such_name


@pytest.mark.parametrize("package", ["basalseis", "basalseis.dem", "basalseis.scenes", "basalseis.analysis",
                                     "basalseis.seismic", "basalseis.regimes"])
def test_every_name_a_package_lists_is_there(package):
    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, (package, name)


def _module_imports():
    """Every import between basalseis modules (module level and inside functions)."""
    import ast
    import pathlib

    import basalseis

    root = pathlib.Path(basalseis.__file__).parent
    modules = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    edges = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                for alias in node.names:
                    full = f"{stem}.{alias.name}"
                    targets.append(full if full in modules else stem)
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for target in targets:
                if target in modules and target != name and not name.startswith(target + "."):
                    edges.setdefault(name, set()).add(target)
    return modules, edges


def test_no_import_cycles_between_modules():
    """The three cycles of the flat layout (system -> fluid -> rheology -> system; green, lamb
    and synthesis) stay cut: no module reaches itself, lazy imports included.  Package
    ``__init__`` files, which only name their rooms, are left out."""
    modules, edges = _module_imports()
    inits = {name for name, path in modules.items() if path.name == "__init__.py"}
    graph = {a: {b for b in bs if b not in inits} for a, bs in edges.items() if a not in inits}
    cycles, state, stack = [], {}, []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert not cycles, cycles


def test_the_cycle_check_sees_a_lazy_import():
    """The check above can fail: the graph holds the lazy import of the fluid in System.set_fluid."""
    _, edges = _module_imports()
    assert "basalseis.dem.fluid" in edges["basalseis.dem.system"]
    assert "basalseis.dem.fluid_kernels" in edges["basalseis.dem.engine"]


def test_old_constant_and_argument_names_warn_and_still_work():
    from basalseis import _deprecation
    from basalseis.seismic import synthesis

    _deprecation._warned.clear()
    with pytest.warns(DeprecationWarning, match="'PSD_UNITS' is now called 'GROUND_PSD_UNITS'"):
        assert synthesis.PSD_UNITS is synthesis.GROUND_PSD_UNITS
    from basalseis import plot
    from basalseis.regimes import table

    assert plot.REGIME_BOUNDARIES is table.REGIME_BOUNDARIES  # one definition


def test_renamed_keywords_go_through_once_with_a_warning():
    from basalseis._deprecation import renamed

    @renamed(old="new")
    def f(*, new=1):
        return new

    with pytest.warns(DeprecationWarning, match="'old' is now called 'new'"):
        assert f(old=5) == 5
    assert f(new=6) == 6
    with pytest.raises(TypeError, match="got both 'old' and 'new'"):
        f(old=1, new=2)
