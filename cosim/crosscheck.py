"""``python -m cosim.crosscheck``: the command of cosim.studies.crosscheck, under the name
it is documented by (the studies moved to cosim/studies/, issue 25). FMI Cross-Check
artifacts of the project's FMUs: ``python -m cosim.crosscheck``.
"""
from cosim.studies.crosscheck import main

if __name__ == "__main__":
    raise SystemExit(main())
