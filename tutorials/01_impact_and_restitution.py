# %% [markdown]
# # Impact and restitution
#
# Two 5 mm grains of the seed's material collide head on. The linear
# spring–dashpot contact (seed Eqs. FC, DAMP, TCOL) is built so that they
# rebound with restitution e_n and touch for t_col = pi / omega_d. Run with
# `python tutorials/01_impact_and_restitution.py [--quick]`.

# %%
import sys

import numpy as np

import basalseis
from basalseis.dem import System

quick = "--quick" in sys.argv
diameter = 0.005                      # m
restitutions = [0.3, 0.6, 0.9] if quick else [0.05, 0.3, 0.6, 0.9, 0.99]

# %% [markdown]
# For each e_n: build a system without gravity, put the grains almost in
# contact, approaching at 0.5 m/s each, and run three collision times.

# %%
print(f"{'e_n':>6} {'measured':>10} {'t_col [us]':>11} {'steps/collision':>16}")
for e in restitutions:
    mat = basalseis.Material(diameter, 1050.0, restitution=e, friction=0.0)
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat, dt_factor=100)
    gap = 2.6 * sim.dt                # m: the contact starts within the third step
    sim.add_particles([[0.02, 0.025, 0.025], [0.02 + diameter + gap, 0.025, 0.025]],
                      diameter / 2, velocity=[[0.5, 0, 0], [-0.5, 0, 0]])
    sim.run(duration=3 * mat.collision_time)
    v = sim.velocities
    measured = (v[1, 0] - v[0, 0]) / 1.0
    print(f"{e:6.2f} {measured:10.5f} {mat.collision_time * 1e6:11.3f} "
          f"{mat.collision_time / sim.dt:16.0f}")
    assert abs(measured - e) < 5e-3 * e

# %% [markdown]
# The seed prints Eq. DAMP with `pi` where `pi^2` belongs; with the typo the
# damping would be too strong:

# %%
e = 0.6
typo = 2 * abs(np.log(e)) / np.sqrt(np.pi + np.log(e) ** 2)
print(f"damping factor c_e: correct {basalseis.dem.material.damping_factor(e):.4f}, "
      f"as printed {typo:.4f}")
