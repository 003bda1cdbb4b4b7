"""``python -m cosim.step_table``: the command of cosim.studies.step_table, under the name
it is documented by (the studies moved to cosim/studies/, issue 25). The communication-
step table of docs/results.md from a step study's runs: ``python -m cosim.step_table
DIR`` (DIR: the output folder of ``python -m cosim.experiment run
experiments/step_study.toml --out DIR``).
"""
from cosim.studies.step_table import main

if __name__ == "__main__":
    raise SystemExit(main())
