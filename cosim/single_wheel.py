"""``python -m cosim.single_wheel``: the command of cosim.studies.single_wheel, under the
name it is documented by (the studies moved to cosim/studies/, issue 25). Single-wheel
testbed: ``python -m cosim.single_wheel``.
"""
from cosim.studies.single_wheel import main

if __name__ == "__main__":
    raise SystemExit(main())
