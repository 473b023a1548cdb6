"""The arm stack's bringup: run a scenario (`arm_bringup.run`), the `arm` command, the launcher, the process
layouts and containers, sweeps."""


def run(scenario: str, settings: dict | None = None, out=None, **options):
    """Run a scenario through the stack and analyse it (arm_bringup.scenario_run.run) -> scenario_run.Run."""
    from arm_bringup.scenario_run import run as run_scenario   # the launcher loads on first use, not on import
    return run_scenario(scenario, settings, out, **options)
