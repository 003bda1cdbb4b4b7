"""Studies with the models, each a command (run by its documented name, e.g.
``python -m cosim.paper_cases``): the paper's cases (paper_cases), the communication-step
table (step_table), the rigid-contact reference (rigid_reference), the FMI Cross-Check
artifacts (crosscheck), the single-wheel testbed (single_wheel), the model against
published single-wheel tests (validation), the climbable grade (climb) and the
wheel-soil plots (wheel_soil_plots)."""
