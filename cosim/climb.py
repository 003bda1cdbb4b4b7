"""``python -m cosim.climb``: the command of cosim.studies.climb, under the name it is
documented by (the studies moved to cosim/studies/, issue 25). Climbable grade against
slip of a wheel in the single-wheel rig: ``python -m cosim.climb --out DIR``.
"""
from cosim.studies.climb import main

if __name__ == "__main__":
    raise SystemExit(main())
