"""Safe navigation on the identified walker (the paper's case study).

Modules, lower first:
  scenario              typed YAML scenario: cylinders, arches, goal (ScenarioError)
  global_planner        grid A* + shortcutting -> GlobalPath (arc-length queries)
  command_filter        0.5 Hz first-order low-pass filter (Drake FirstOrderLowPassFilter)
  state_estimator       steady-state Kalman filter of the identified model
  mpc_dcbf              MPC-DCBF MathematicalProgram (convex QP per step or NLP)
  local_planner_system  LocalPlannerSystem: periodic MPC, fallbacks, records
  diagram               MakeNavigationDiagram(scenario, model, config, walker_factory=...)
  simulation            simulate_navigation -> NavigationRun (the measured figures, falls)
  margin                the DCBF margin measured from the prediction's drift on logged runs

Only the walker contract is assumed of the walker: ``command`` in,
``measured_outputs`` and ``pose_world`` out, and optionally
``SetInitialConditions(context, pose_world, command)`` and
``FallReason(root_context)`` (the walkers of ``drake_cassie.walkers``).
"""
