"""Simulator of the peel-front model of adhesive tape (k0-model and visco-elastic model).

Kumar & Ananthakrishna, "Influence of visco-elastic nature on the intermittent peel front
dynamics of the adhesive tape"; see ``docs/simulator.md``.

Public API (import from the submodules; importing this package compiles nothing):

- :func:`simulator.run.simulate` -> :class:`simulator.run.SimulationResult` (``.save(path)``)
- :func:`simulator.run.load_result`, :class:`simulator.run.SimulationInterrupted`
- :func:`simulator.scene.load_scene`, :func:`simulator.scene.scene_from_toml`,
  :func:`simulator.scene.preset_names`, :class:`simulator.scene.Scene`
- :mod:`simulator.model`: ``phi``, ``dphi``, ``peel_force``, ``derived_constants``,
  ``stiffness``, ``r_ae`` and the constants ``V_MAX``, ``F_MAX``, ``VS_MIN``, ``PHI_MIN``
- :func:`simulator.lyapunov.lle_run` (two nearby trajectories) and
  :func:`simulator.lyapunov.lle_tangent` (the variational equation, a second method);
  :func:`simulator.integrators.base.integrate` with
  :class:`simulator.integrators.base.Problem` (the jitted Rodas5P integrator)
- CLI: :data:`simulator.cli.simulate_command`, :data:`simulator.cli.scenes_command`
"""
