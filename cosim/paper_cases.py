"""``python -m cosim.paper_cases``: the command of cosim.studies.paper_cases, under the
name it is documented by (the studies moved to cosim/studies/, issue 25). The paper's
experiments in one command: ``python -m cosim.paper_cases --out DIR``.
"""
from cosim.studies.paper_cases import main

if __name__ == "__main__":
    raise SystemExit(main())
