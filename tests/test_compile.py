"""A scene compiles only the kernels it calls (basalseis.dem.engine's variants).

The first run after an install compiles the engine (benchmarks/README.md, "First
compilation"), so :mod:`basalseis.dem.engine` keeps one compiled :func:`advance` per
kind of scene -- with or without friction, dry or submerged, one parallel region
per run of steps or two per step -- chosen in Python, and each variant calls only
the kernels its scene needs.  The cold-compile test runs in a child process with an
empty ``NUMBA_CACHE_DIR`` (a cached kernel is loaded, not compiled, and loading a
caller does not touch its callees' dispatchers) and reads the dispatchers'
``signatures`` there.
"""
import json
import os
import subprocess
import sys

import pytest

from basalseis.dem import engine


def test_advance_kernel_picks_one_variant_per_kind_of_scene():
    """Six variants: friction or none, times dry in one region, dry in two, submerged
    (which never runs in one region, whatever ``one_region`` says)."""
    kinds = {(f, w, o): engine.advance_kernel(f, w, o)
             for f in (True, False) for w in (True, False) for o in (True, False)}
    assert len({id(k) for k in kinds.values()}) == 6
    for f in (True, False):
        assert kinds[(f, True, True)] is kinds[(f, True, False)]
        assert kinds[(f, False, True)] is not kinds[(f, False, False)]
    assert kinds[(True, False, True)] is not kinds[(False, False, True)]


def _reachable(kernel):
    """The objects ``kernel`` can call once Numba has pruned the branches on its
    constant free variables (what its type inference, hence its compilation,
    reaches)."""
    from numba.core import analysis, compiler, ir, types

    func_ir = compiler.run_frontend(kernel.py_func)
    analysis.dead_branch_prune(func_ir, (types.int64,) * kernel.py_func.__code__.co_argcount)
    return [stmt.value.value for block in func_ir.blocks.values() for stmt in block.body
            if isinstance(stmt, ir.Assign) and isinstance(stmt.value, (ir.Global, ir.FreeVar))]


@pytest.mark.parametrize("frictional", [True, False])
@pytest.mark.parametrize("wet, blocks", [(False, True), (False, False), (True, False)])
def test_each_variant_reaches_only_its_scenes_kernels(frictional, wet, blocks):
    """Dry variants never reach the fluid kernels, only the one-region variant the
    step block, and no variant the other friction's kernels."""
    from basalseis.dem import fluid_kernels

    reached = _reachable(engine._ADVANCE[(frictional, wet, blocks)])

    def reaches(kernel):
        return any(obj is kernel for obj in reached)

    assert reaches(fluid_kernels.fluid_forces) == wet
    assert reaches(fluid_kernels.fluid_step) == wet
    assert reaches(engine._STEP_BLOCK[frictional]) == blocks
    assert reaches(engine._PAIR_FORCES[frictional])
    assert not reaches(engine._STEP_BLOCK[not frictional])
    assert not reaches(engine._PAIR_FORCES[not frictional])


_DRY_SMOOTH = """
import collections
import json

import numpy as np
from numba.core import event

compiled = collections.defaultdict(set)  # qualname -> {(dispatcher id, argument types)}


class Count(event.Listener):
    def on_start(self, ev):
        d = ev.data["dispatcher"]
        compiled[d.py_func.__module__ + "." + d.py_func.__qualname__].add(
            (id(d), str(ev.data["args"])))

    def on_end(self, ev):
        pass


event.register("numba:compile", Count())

from basalseis.dem import Material, System, coarse_grain, engine, fluid_kernels, network
from basalseis.dem.packing import loose_lattice

d = 0.005
mat = Material(d, 1050.0, restitution=0.6, friction=0.0)
side = 5 * 1.2 * d
sim = System(box=(side, side, side), periodic=(True, False, True), gravity=(0, -9.81, 0),
             material=mat, dt_factor=20)
sim.add_wall("y", 0.0)
x = loose_lattice([0, 0, 0], [side, side, side], d, spacing=1.2, jitter=0.05, seed=1)
sim.add_particles(x, d / 2, velocity=np.random.default_rng(1).normal(0, 0.3, x.shape))
sim.run(steps=300)
assert sim._block_steps > 0  # the one-region loop ran

kernels = {
    "fluid_forces": fluid_kernels.fluid_forces, "fluid_step": fluid_kernels.fluid_step,
    "deposit": fluid_kernels.deposit,
    "particle_profile": coarse_grain.particle_profile,
    "fluctuation_profile": coarse_grain.fluctuation_profile,
    "contact_profile": coarse_grain.contact_profile,
    "list_contacts": network.list_contacts, "elastic_energy": engine.elastic_energy,
    "step_block frictional": engine._STEP_BLOCK[True],
    "pair_forces frictional": engine._PAIR_FORCES[True],
    "evaluate_forces frictional": engine._EVALUATE_FORCES[True],
    "step_block smooth": engine._STEP_BLOCK[False],
    "pair_forces smooth": engine._PAIR_FORCES[False],
    "reduce_kick": engine.reduce_kick,
}
out = {name: len(k.signatures) for name, k in kernels.items()}
out["advance"] = {repr(key): len(k.signatures) for key, k in engine._ADVANCE.items()}
# the parallel region inside the step block: one dispatcher, one signature
out["compiled"] = sorted(name for name, done in compiled.items() if done)
out["region"] = len(compiled["basalseis.dem.engine._step_block_for.<locals>.region_"])
print(json.dumps(out))
"""


def _run_dry_smooth(tmp_path, hash_seed):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), NUMBA_NUM_THREADS="1",
               PYTHONHASHSEED=str(hash_seed))
    done = subprocess.run([sys.executable, "-c", _DRY_SMOOTH], capture_output=True, text=True,
                          env=env, timeout=1500, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # a cold compile of the dry engine: 1-2 minutes on 2 busy cores
def test_dry_scene_compiles_neither_fluid_nor_coarse_graining_nor_friction(tmp_path):
    """A dry frictionless scene run without rheology, on an empty cache: the fluid,
    coarse-graining and contact-listing kernels and the frictional variants are not
    compiled, and each kernel it runs is compiled once (no second specialisation for
    a literal argument type).  A second process (another string-hash seed) on the same
    cache compiles nothing: the factory-made variants load from disk like the rest
    (``basalseis._numba.stable_uuid``)."""
    out = _run_dry_smooth(tmp_path, 1)
    again = _run_dry_smooth(tmp_path, 2)
    assert out["compiled"], "the first run on an empty cache must compile"
    assert again["compiled"] == []
    for name in ("fluid_forces", "fluid_step", "deposit", "particle_profile",
                 "fluctuation_profile", "contact_profile", "list_contacts", "elastic_energy",
                 "step_block frictional", "pair_forces frictional",
                 "evaluate_forces frictional"):
        assert out[name] == 0, name
    assert out["step_block smooth"] == 1
    assert out["region"] == 1
    assert out["pair_forces smooth"] == 1
    # one particle pass for the steps and the force evaluation (kick is a run-time flag)
    assert out["reduce_kick"] == 1
    assert out["advance"] == {repr(key): int(key == (False, False, True))
                              for key in engine._ADVANCE}


_CACHE_KEYS = """
import hashlib
import json

from numba.core.serialize import dumps

from basalseis.dem import engine

keys = {}
for table in ("_ADVANCE", "_STEP_BLOCK", "_PAIR_FORCES", "_EVALUATE_FORCES"):
    for variant, kernel in getattr(engine, table).items():
        cells = tuple(c.cell_contents for c in kernel.py_func.__closure__)
        keys[f"{table}{variant}"] = hashlib.sha256(dumps(cells)).hexdigest()
print(json.dumps(keys))
"""


def test_variants_have_the_same_cache_key_in_every_process():
    """Numba keys a closure's disk cache by a pickle of its cells (dispatchers, with
    their uuid and options), so the engine's variants load from the cache only if
    that pickle is the same in every process, whatever the string-hash seed (a set
    of fast-math flags, say, would pickle in another order)."""
    keys = []
    for seed in (1, 2):
        env = dict(os.environ, PYTHONHASHSEED=str(seed))
        done = subprocess.run([sys.executable, "-c", _CACHE_KEYS], capture_output=True,
                              text=True, env=env, timeout=300)
        assert done.returncode == 0, done.stderr
        keys.append(json.loads(done.stdout.strip().splitlines()[-1]))
    assert len(keys[0]) == 12
    assert keys[0] == keys[1]
