"""ocplab from Python: scenarios, models, planning with any backend, the closed loop,
sweeps, Monte Carlo campaigns, tuning and stage-wise QPs (docs/python.md).

    import ocplab
    s = ocplab.Scenario.load("step")
    s["horizon.knots"] = 201
    plan = ocplab.plan(s, backend="altro")
    plan.states            # numpy array (knots, nx), columns plan.state_names
    run = ocplab.run("step", out="results/run_step")
    run.steps["e_p"]       # numpy array, one entry per controller tick

Every long call releases the GIL and stops on Ctrl-C (KeyboardInterrupt).  Bad input
raises ocplab.ValidationError (a ValueError) whose `field` names the offending key.
"""
from ._ocplab import (  # noqa: F401  (the public API)
    PlanResult,
    QP,
    RunResult,
    Scenario,
    ValidationError,
    __version__,
    backends,
    compare,
    data_directory,
    model,
    montecarlo,
    plan,
    run,
    shipped_scenarios,
    sweep,
    tune,
)

__all__ = [
    "PlanResult", "QP", "RunResult", "Scenario", "ValidationError", "__version__", "backends", "compare",
    "data_directory", "model", "montecarlo", "plan", "run", "shipped_scenarios", "sweep", "tune",
]
